#include "tai_chi.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace ti::studio {

namespace {

using V3 = Eigen::Vector3d;
using Q = Eigen::Quaterniond;
constexpr double kPi = std::numbers::pi;

int need(const core::Skeleton& s, const std::string& name) {
  return s.require(name, "tai-chi motion");
}

Q yaw(double a) {
  return Q(Eigen::AngleAxisd(a, V3::UnitY()));
}
Q pitch(double a) {
  return Q(Eigen::AngleAxisd(a, V3::UnitX()));
}
Q roll(double a) {
  return Q(Eigen::AngleAxisd(a, V3::UnitZ()));
}

// Smooth window: 0 outside [a, b], 1 inside [a + r, b - r], cosine ramps of length r.
double window(double x, double a, double b, double r) {
  if (x <= a || x >= b)
    return 0;
  if (x < a + r)
    return 0.5 - 0.5 * std::cos(kPi * (x - a) / r);
  if (x > b - r)
    return 0.5 - 0.5 * std::cos(kPi * (b - x) / r);
  return 1;
}

// Rotation that takes unit vector `from` to unit vector `to` (the shortest arc).
Q arc(const V3& from, const V3& to) {
  return Q::FromTwoVectors(from, to.normalized());
}

struct ArmTarget {
  V3 upper, fore;  // directions in the chest frame (rest axes), performer's own side = +x
};

}  // namespace

TaiChiMotion::TaiChiMotion(core::Skeleton skeleton, TaiChiOptions options)
    : skeleton_(std::move(skeleton)), options_(options) {
  skeleton_.validate();
  if (!(options_.turn_period_s > 0) || !(options_.speed > 0))
    throw core::Error("tai-chi motion: the turn period and the speed must be positive");
  ix_.pelvis = need(skeleton_, "pelvis");
  ix_.spine = need(skeleton_, "spine");
  ix_.chest = need(skeleton_, "chest");
  ix_.neck = need(skeleton_, "neck");
  ix_.head = need(skeleton_, "head");
  const char* sides[2] = {"_l", "_r"};
  for (int s = 0; s < 2; ++s) {
    const std::string x = sides[s];
    ix_.upper_arm[s] = need(skeleton_, ("upper_arm" + x).c_str());
    ix_.forearm[s] = need(skeleton_, ("forearm" + x).c_str());
    ix_.hand[s] = need(skeleton_, ("hand" + x).c_str());
    ix_.thigh[s] = need(skeleton_, ("thigh" + x).c_str());
    ix_.shin[s] = need(skeleton_, ("shin" + x).c_str());
    ix_.foot[s] = need(skeleton_, ("foot" + x).c_str());
  }
}

// Long as one piece: the form's phases blended into one pose, body, arms, head, then legs.
core::Pose TaiChiMotion::pose_at(double t_s) const {
  const double t = std::max(0.0, t_s) * options_.speed;
  // The form is laid out on a 24-unit timeline played over 30 s.
  const double form = std::fmod(t * 0.8, 24.0);
  const auto& L = skeleton_.links;
  std::vector<Q> global(L.size(), Q::Identity());

  // Phases, as windows over the 24 s form (periodic): commencement, cloud hands, single whip,
  // cross hands; weights are the windows normalised to sum 1, so every blend is continuous.
  auto periodic = [&](double a, double b, double r) {
    return window(form, a, b, r) + window(form + 24, a, b, r) + window(form - 24, a, b, r);
  };
  const double p_c = periodic(-1.5, 8.5, 1.5), p_h = periodic(7, 19, 1.5);
  const double p_w = periodic(17, 21.5, 2.0), p_x = periodic(19.5, 24.5, 2.0);
  const double p_sum = p_c + p_h + p_w + p_x;
  const double w_c = p_c / p_sum, w_h = p_h / p_sum, w_w = p_w / p_sum, w_x = p_x / p_sum;
  const double cloud = 2 * kPi * (form - 7.0) / 6.0;  // two cloud-hand cycles

  // Whole-body turn, waist turn, weight shift and knee bend.
  const double body_yaw = 2 * kPi * t / options_.turn_period_s;
  const double waist = w_h * 0.42 * std::sin(cloud) + w_w * 0.25 * std::sin(2 * kPi * t / 8);
  const double shift = 0.065 * std::sin(cloud) * w_h + 0.03 * std::sin(2 * kPi * t / 6) * (1 - w_h);
  const double bend = 0.055 + 0.035 * (0.5 - 0.5 * std::cos(2 * kPi * t / 4.0));
  const Q facing = yaw(body_yaw);
  const V3 pelvis_rest = L[ix_.pelvis].joint_rest_m;
  V3 root = pelvis_rest + facing * V3(shift, -bend, 0.025 * std::sin(2 * kPi * t / 5));

  global[ix_.pelvis] = facing * yaw(0.35 * waist) * roll(-1.2 * shift);
  global[ix_.spine] = global[ix_.pelvis] * yaw(0.35 * waist) * pitch(0.06) * roll(0.8 * shift);
  global[ix_.chest] =
      global[ix_.spine] * yaw(0.3 * waist) * pitch(0.04 * std::sin(2 * kPi * t / 4.5));

  // Arms: directions in the chest frame for each phase, blended.
  ArmTarget arm[2];
  for (int s = 0; s < 2; ++s) {
    const double sx = s == 0 ? 1.0 : -1.0;
    const double rise =
        0.25 + 1.2 * (0.5 - 0.5 * std::cos(2 * kPi * std::fmod(form + 24, 24) / 8.0));
    const ArmTarget commence{V3(sx * 0.22, -std::cos(rise), std::sin(rise)),
                             V3(sx * 0.12, -std::cos(rise + 0.35), std::sin(rise + 0.35))};
    // Cloud hands: this arm leads when sin() > 0 for the left arm; the right arm is half a cycle
    // behind, so the forearms cross in front of the chest twice per cycle.
    const double c = std::sin(cloud + (s == 0 ? 0.0 : kPi));
    const double across = 0.5 + 0.5 * c;  // 1 = swept across to the other side
    const double high = 0.5 + 0.5 * std::cos(cloud + (s == 0 ? 0.0 : kPi) - kPi / 2);
    const ArmTarget clouds{V3(sx * (0.5 - 0.65 * across), -0.55 + 0.4 * high, 0.65),
                           V3(sx * (0.3 - 0.95 * across), -0.15 + 0.45 * high, 0.55)};
    const ArmTarget whip{V3(sx * 0.95, -0.25, 0.25), V3(sx * 0.9, -0.05, 0.4)};
    // Cross hands: forearms cross at the wrists in front of the chest, left in front.
    const ArmTarget cross{V3(0.0, -0.45, 0.89), V3(-sx * 0.92, 0.25, s == 0 ? 0.42 : 0.15)};
    arm[s] = {(w_c * commence.upper + w_h * clouds.upper + w_w * whip.upper + w_x * cross.upper)
                  .normalized(),
              // Between the whip and cross hands the forearms swing through the front (their
              // directions there are nearly opposite, so a plain average would pass zero).
              (w_c * commence.fore + w_h * clouds.fore + w_w * whip.fore + w_x * cross.fore +
               V3(0, 0.3, 1.2) * (4 * w_w * w_x))
                  .normalized()};
    const int ua = ix_.upper_arm[s], fa = ix_.forearm[s], ha = ix_.hand[s];
    const Q& chest = global[ix_.chest];
    global[ua] = chest * arc(L[ua].axis_rest(), arm[s].upper);
    global[fa] = chest * arc(L[fa].axis_rest(), arm[s].fore);
    global[ha] = global[fa] * roll(sx * 0.25 * std::sin(2 * kPi * t / 3.0 + s));
  }
  // Head follows the leading hand, with a small nod.
  global[ix_.neck] = global[ix_.chest] * yaw(0.5 * waist);
  global[ix_.head] =
      global[ix_.neck] * yaw(0.4 * waist) * pitch(0.12 + 0.06 * std::sin(2 * kPi * t / 7));

  // Legs: planted feet under the hips (stance in the facing frame), two-bone IK, knees forward.
  for (int s = 0; s < 2; ++s) {
    const double sx = s == 0 ? 1.0 : -1.0;
    const int th = ix_.thigh[s], sh = ix_.shin[s], ft = ix_.foot[s];
    const double a = L[th].length_m(), b = L[sh].length_m();
    const V3 hip = root + global[ix_.pelvis] * (L[th].joint_rest_m - pelvis_rest);
    const V3 ankle_target =
        V3(0, L[ft].joint_rest_m.y(), 0) + facing * V3(sx * 0.13, 0, s == 0 ? 0.06 : -0.04);
    V3 to = ankle_target - hip;
    const double dist = std::clamp(to.norm(), 0.2, a + b - 1e-4);
    to = to.normalized() * dist;
    // Knee bend in the plane containing `to` and the facing direction.
    const V3 fwd = facing * V3::UnitZ();
    V3 side = to.cross(fwd).normalized();
    const double cos_hip = std::clamp((a * a + dist * dist - b * b) / (2 * a * dist), -1.0, 1.0);
    const double hip_angle = std::acos(cos_hip);
    const V3 thigh_dir = Eigen::AngleAxisd(hip_angle, side) * to.normalized();
    const V3 knee = hip + a * thigh_dir;
    const V3 shin_dir = (hip + to - knee).normalized();
    // Twist: the rest axes are vertical; turn with the facing first, then bend.
    const Q base = facing;
    global[th] = arc(base * L[th].axis_rest(), thigh_dir) * base;
    global[sh] = arc(base * L[sh].axis_rest(), shin_dir) * base;
    global[ft] = facing * yaw(sx * 0.2);
  }

  core::Pose pose;
  pose.root_position_m = root;
  pose.local_rotations = core::local_from_global(skeleton_, global);
  return pose;
}

}  // namespace ti::studio
