#include "calibration_start.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "core/error.h"

namespace ti::skeleton {

const char* start_pose_name(StartPose pose) {
  switch (pose) {
    case StartPose::kT:
      return "t-pose";
    case StartPose::kA:
      return "a-pose";
    case StartPose::kAny:
      break;
  }
  return "any";
}

namespace {

constexpr double kDeg = std::numbers::pi / 180;

// Average adult proportions, fractions of the standing height (Drillis and Contini, in Winter,
// Biomechanics and Motor Control of Human Movement, fig. 4.1), for joints the cloud of a still
// performer does not show: where the shoulders and hips sit, how an arm or a leg divides into
// its segments.
constexpr double kPelvis = 0.545, kSpine = 0.60, kChest = 0.70, kNeck = 0.83, kHead = 0.89;
constexpr double kShoulderHeight = 0.815, kShoulderHalfWidth = 0.105;
constexpr double kUpperArm = 0.186, kForearm = 0.146, kHand = 0.108;
constexpr double kHipHeight = 0.53, kHipHalfWidth = 0.05;
constexpr double kThigh = 0.245, kShin = 0.246, kAnkleHeight = 0.039;
constexpr double kFootForward = 0.11, kFootDown = 0.02;

double percentile(std::vector<double> v, double p) {
  if (v.empty())
    return 0;
  const std::size_t k = std::min(v.size() - 1, std::size_t(p * double(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

// The direction through `origin` that the points lie along (the main axis of their second moment
// about it), pointing the way the points do.
Eigen::Vector3d axis_through(const std::vector<Eigen::Vector3d>& points,
                             const Eigen::Vector3d& origin) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    m += (p - origin) * (p - origin).transpose();
    mean += p - origin;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  Eigen::Vector3d d = eig.eigenvectors().col(2);
  return d.dot(mean) < 0 ? Eigen::Vector3d(-d) : d;
}

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace

// Long as one piece: steps 1-5 measure the posture in order, each in the frame of the one before.
CalibrationStart fit_calibration_pose(const core::PointCloud& cloud,
                                      const CalibrationStartOptions& o) {
  check_radius_options(o.radii);
  if (!(o.min_height_m > 0) || !(o.max_height_m > o.min_height_m) || !(o.min_explained >= 0) ||
      !(o.min_explained <= 1) || !(o.max_side_difference > 0))
    throw core::Error("calibration start: options out of range");
  CalibrationStart out;
  std::vector<Eigen::Vector3d> p;
  p.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f q = cloud.position(i);
    if (q.allFinite())
      p.push_back(q.cast<double>());
  }
  if (p.size() < 500) {
    out.reason = format("%zu points: nobody in view", p.size());
    return out;
  }
  // 1. Height and the body's vertical axis.
  std::vector<double> ys;
  for (const auto& q : p)
    ys.push_back(q.y());
  const double h = percentile(ys, 0.998);
  out.height_m = h;
  if (h < o.min_height_m || h > o.max_height_m) {
    out.reason = format(
        "the cloud's top is %.2f m above the floor: nobody standing upright "
        "(expected %.1f to %.1f m)",
        h, o.min_height_m, o.max_height_m);
    return out;
  }
  std::vector<double> hx, hz;
  for (const auto& q : p)
    if (q.y() > 0.35 * h && q.y() < 0.5 * h) {
      hx.push_back(q.x());
      hz.push_back(q.z());
    }
  if (hx.size() < 50) {
    out.reason = "no points at hip height";
    return out;
  }
  const Eigen::Vector3d centre(percentile(hx, 0.5), 0, percentile(hz, 0.5));

  // 2. Left-right, then front and back.
  Eigen::Matrix2d spread = Eigen::Matrix2d::Zero();
  for (const auto& q : p)
    if (q.y() > 0.5 * h && q.y() < 0.85 * h) {
      const Eigen::Vector2d d(q.x() - centre.x(), q.z() - centre.z());
      spread += d * d.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig2(spread);
  const Eigen::Vector2d side2 = eig2.eigenvectors().col(1);
  Eigen::Vector3d forward(-side2.y(), 0, side2.x());
  double feet = 0, shins = 0;
  int nf = 0, ns = 0;
  for (const auto& q : p) {
    const double f = (q - centre).dot(forward);
    if (q.y() < 0.045 * h) {
      feet += f;
      ++nf;
    } else if (q.y() > 0.1 * h && q.y() < 0.2 * h) {
      shins += f;
      ++ns;
    }
  }
  if (nf < 20 || ns < 20) {
    out.reason = "the feet or shins are not in view";
    return out;
  }
  const double toes = feet / nf - shins / ns;
  if (std::abs(toes) < 0.01 * h) {
    out.reason = format(
        "the feet reach %.0f mm beyond the shins: cannot tell the front from the "
        "back",
        1000 * std::abs(toes));
    return out;
  }
  if (toes < 0)
    forward = -forward;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d left = up.cross(forward);
  const double heading = std::atan2(forward.x(), forward.z());
  out.heading_deg = heading / kDeg;
  // Canonical frame: x the performer's left, y up, z forward, origin on the floor at the axis.
  Eigen::Matrix3d to_world;
  to_world.col(0) = left;
  to_world.col(1) = up;
  to_world.col(2) = forward;
  std::vector<Eigen::Vector3d> c;
  c.reserve(p.size());
  for (const auto& q : p)
    c.push_back(to_world.transpose() * (q - centre));

  // 3. Arms and legs.
  Eigen::Vector3d arm_dir[2], leg_dir[2];
  double arm_length[2], leg_length[2];
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;
    const Eigen::Vector3d shoulder(sx * kShoulderHalfWidth * h, kShoulderHeight * h, 0);
    const Eigen::Vector3d hip(sx * kHipHalfWidth * h, kHipHeight * h, 0);
    std::vector<Eigen::Vector3d> arm, leg;
    for (const auto& q : c) {
      if (sx * q.x() > 0.2 * h && q.y() > 0.35 * h)
        arm.push_back(q);
      else if (sx * q.x() > 0 && q.y() > 0.1 * h && q.y() < 0.45 * h)
        leg.push_back(q);
    }
    const char* name = side == 0 ? "left" : "right";
    if (arm.size() < 30) {
      out.reason = format(
          "no %s arm beside the body: stand with the arms out sideways (T-pose "
          "or A-pose)",
          name);
      return out;
    }
    if (leg.size() < 30) {
      out.reason = format("no %s leg", name);
      return out;
    }
    arm_dir[side] = axis_through(arm, shoulder);
    std::vector<double> reach;
    for (const auto& q : arm)
      reach.push_back((q - shoulder).dot(arm_dir[side]));
    arm_length[side] = percentile(reach, 0.99);
    out.arm_angle_deg[side] = std::asin(std::clamp(-arm_dir[side].y(), -1.0, 1.0)) / kDeg;
    leg_dir[side] = axis_through(leg, hip);
    if (leg_dir[side].y() > -0.8) {
      out.reason = format("the %s leg is %.0f degrees from the vertical: stand straight", name,
                          std::acos(std::clamp(-leg_dir[side].y(), -1.0, 1.0)) / kDeg);
      return out;
    }
    leg_length[side] = (hip.y() - kAnkleHeight * h) / -leg_dir[side].y();
  }
  const double mean_angle = (out.arm_angle_deg[0] + out.arm_angle_deg[1]) / 2;
  if (std::abs(out.arm_angle_deg[0] - out.arm_angle_deg[1]) > 15) {
    out.reason = format("the arms are %.0f and %.0f degrees down: hold them alike",
                        out.arm_angle_deg[0], out.arm_angle_deg[1]);
    return out;
  }
  if (mean_angle < 20 && mean_angle > -15)
    out.seen = StartPose::kT;
  else if (mean_angle >= 25 && mean_angle <= 65)
    out.seen = StartPose::kA;
  if (out.seen == StartPose::kAny || (o.pose != StartPose::kAny && o.pose != out.seen)) {
    out.reason = format("the arms are %.0f degrees below the horizontal: not %s", mean_angle,
                        o.pose == StartPose::kAny ? "a T-pose (0) or an A-pose (45)"
                        : o.pose == StartPose::kT ? "a T-pose (0)"
                                                  : "an A-pose (45)");
    return out;
  }
  for (const auto& [a, b, what] : {std::tuple{arm_length[0], arm_length[1], "arms"},
                                   std::tuple{leg_length[0], leg_length[1], "legs"}})
    if (std::abs(a - b) > o.max_side_difference * (a + b) / 2) {
      out.reason = format("the %s measure %.0f and %.0f mm: not a clear view of both", what,
                          1000 * a, 1000 * b);
      return out;
    }

  // 4. The skeleton in the measured posture (canonical frame), and its first pose.
  using core::make_link;
  core::Skeleton& s = out.skeleton;
  using V = Eigen::Vector3d;
  s.links.push_back(make_link("pelvis", -1, V(0, kPelvis * h, 0), V(0, kSpine * h, 0), 0.085 * h));
  s.links.push_back(make_link("spine", 0, V(0, kSpine * h, 0), V(0, kChest * h, 0), 0.075 * h));
  s.links.push_back(make_link("chest", 1, V(0, kChest * h, 0), V(0, kNeck * h, 0), 0.085 * h));
  s.links.push_back(make_link("neck", 2, V(0, kNeck * h, 0), V(0, kHead * h, 0), 0.03 * h));
  s.links.push_back(make_link("head", 3, V(0, kHead * h, 0), V(0, h, 0), 0.055 * h));
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;
    const bool l = side == 0;
    const V shoulder(sx * kShoulderHalfWidth * h, kShoulderHeight * h, 0);
    const double arm_total = kUpperArm + kForearm + kHand;
    const V elbow = shoulder + arm_length[side] * kUpperArm / arm_total * arm_dir[side];
    const V wrist = elbow + arm_length[side] * kForearm / arm_total * arm_dir[side];
    const V tip = shoulder + arm_length[side] * arm_dir[side];
    const int ua = s.size();
    s.links.push_back(make_link(l ? "upper_arm_l" : "upper_arm_r", 2, shoulder, elbow, 0.027 * h));
    s.links.push_back(make_link(l ? "forearm_l" : "forearm_r", ua, elbow, wrist, 0.022 * h));
    s.links.push_back(make_link(l ? "hand_l" : "hand_r", ua + 1, wrist, tip, 0.02 * h));
  }
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1 : -1;
    const bool l = side == 0;
    const V hip(sx * kHipHalfWidth * h, kHipHeight * h, 0);
    const V knee = hip + leg_length[side] * kThigh / (kThigh + kShin) * leg_dir[side];
    const V ankle = hip + leg_length[side] * leg_dir[side];
    const V toe = ankle + V(0, -kFootDown * h, kFootForward * h);
    const int th = s.size();
    s.links.push_back(make_link(l ? "thigh_l" : "thigh_r", 0, hip, knee, 0.045 * h));
    s.links.push_back(make_link(l ? "shin_l" : "shin_r", th, knee, ankle, 0.032 * h));
    s.links.push_back(make_link(l ? "foot_l" : "foot_r", th + 1, ankle, toe, 0.023 * h));
  }
  s.validate();
  out.pose = core::Pose::rest(s);
  out.pose.local_rotations[0] = Eigen::Quaterniond(to_world);
  out.pose.root_position_m = centre + to_world * s.links[0].joint_rest_m;

  // 5. Radii, and how much of the cloud the links explain.
  const auto transforms = core::forward_kinematics(s, out.pose);
  s = measure_radii(cloud, s, transforms, o.radii, o.segmentation).skeleton;
  const Segmentation seg = segment_points(cloud, s, transforms, o.segmentation);
  std::size_t explained = 0;
  for (int l : seg.link)
    explained += l >= 0;
  out.explained = double(explained) / double(std::max<std::size_t>(1, seg.link.size()));
  if (out.explained < o.min_explained) {
    out.reason = format(
        "the links explain %.0f %% of the points (at least %.0f %% needed): not "
        "a clear view of one person in the pose",
        100 * out.explained, 100 * o.min_explained);
    return out;
  }
  out.confident = true;
  return out;
}

}  // namespace ti::skeleton
