#include "bvh_motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/error.h"

namespace ti::studio {

namespace {

using core::Error;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// ---------------------------------------------------------------------------------------------
// Naming schemes. Names are compared normalized: see normalize_joint_name(). In a scheme's
// names, "<Side>" stands for Left/Right and "<s>" for l/r, for the links with a side.

struct SchemeLink {
  const char* link;  // a performer link, without "_l"/"_r" for the sided ones
  std::vector<const char*> names;
};

struct Scheme {
  const char* name;
  std::vector<const char*> all_of;  // the file must have all of these (left side)
  std::vector<const char*> any_of;  // ... and one of these, when not empty
  std::vector<SchemeLink> links;
};

// Long as one piece: a table of the naming schemes, not code.
const std::vector<Scheme>& schemes() {
  static const std::vector<Scheme> kSchemes = {
      {"cmu-cgspeed",
       {"LeftHip", "LeftKnee", "LeftShoulder", "LeftElbow"},
       {"LHipJoint", "lowerback", "LeftCollar", "lowerneck"},
       {{"pelvis", {"Hips"}},
        {"spine", {"lowerback"}},
        {"chest", {"Chest", "Chest2"}},
        {"neck", {"lowerneck", "Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Shoulder"}},
        {"forearm", {"<Side>Elbow"}},
        {"hand", {"<Side>Wrist"}},
        {"thigh", {"<Side>Hip"}},
        {"shin", {"<Side>Knee"}},
        {"foot", {"<Side>Ankle"}}}},
      {"cmu",
       {"LeftUpLeg", "LeftArm"},
       {"LHipJoint", "LowerBack"},
       {{"pelvis", {"Hips"}},
        {"spine", {"LowerBack"}},
        {"chest", {"Spine", "Spine1"}},
        {"neck", {"Neck", "Neck1"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Arm"}},
        {"forearm", {"<Side>ForeArm"}},
        {"hand", {"<Side>Hand"}},
        {"thigh", {"<Side>UpLeg"}},
        {"shin", {"<Side>Leg"}},
        {"foot", {"<Side>Foot"}}}},
      {"mixamo",
       {"LeftUpLeg", "LeftArm"},
       {},
       {{"pelvis", {"Hips"}},
        {"spine", {"Spine"}},
        {"chest", {"Spine1", "Spine2"}},
        {"neck", {"Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Arm"}},
        {"forearm", {"<Side>ForeArm"}},
        {"hand", {"<Side>Hand"}},
        {"thigh", {"<Side>UpLeg"}},
        {"shin", {"<Side>Leg"}},
        {"foot", {"<Side>Foot"}}}},
      {"daz",
       {},
       {"lShldr", "lShldrBend"},
       {{"pelvis", {"hip", "pelvis", "hips"}},
        {"spine", {"abdomen", "abdomenLower", "abdomen1"}},
        {"chest", {"chest", "chestLower", "abdomen2", "chestUpper"}},
        {"neck", {"neck", "neckLower"}},
        {"head", {"head"}},
        {"upper_arm", {"<s>Shldr", "<s>ShldrBend"}},
        {"forearm", {"<s>ForeArm", "<s>ForearmBend"}},
        {"hand", {"<s>Hand"}},
        {"thigh", {"<s>Thigh", "<s>ThighBend"}},
        {"shin", {"<s>Shin"}},
        {"foot", {"<s>Foot"}}}},
      {"biped",
       {"L UpperArm", "L Calf"},
       {},
       {{"pelvis", {"Pelvis", "Bip01"}},
        {"spine", {"Spine"}},
        {"chest", {"Spine1", "Spine2"}},
        {"neck", {"Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<s> UpperArm"}},
        {"forearm", {"<s> Forearm"}},
        {"hand", {"<s> Hand"}},
        {"thigh", {"<s> Thigh"}},
        {"shin", {"<s> Calf"}},
        {"foot", {"<s> Foot"}}}},
      {"generic",
       {},
       {},
       {{"pelvis", {"Hips", "Hip", "Pelvis"}},
        {"spine", {"Spine", "Abdomen", "LowerBack", "Spine_01", "Torso"}},
        {"chest", {"Chest", "UpperChest", "Spine2", "Spine_02", "Spine1", "Chest2", "Thorax"}},
        {"neck", {"Neck", "LowerNeck", "Neck_01", "Neck1"}},
        {"head", {"Head"}},
        {"upper_arm",
         {"<Side>UpperArm", "<Side>Arm", "UpperArm_<s>", "<s>UpperArm", "<s>Shldr",
          "<Side>Shoulder", "<s>Arm", "<s>Shoulder"}},
        {"forearm",
         {"<Side>ForeArm", "<Side>LowerArm", "LowerArm_<s>", "ForeArm_<s>", "<s>ForeArm",
          "<Side>Elbow", "<s>Elbow"}},
        {"hand", {"<Side>Hand", "Hand_<s>", "<s>Hand", "<Side>Wrist", "<s>Wrist"}},
        {"thigh",
         {"<Side>UpLeg", "<Side>UpperLeg", "<Side>Thigh", "Thigh_<s>", "UpperLeg_<s>", "<s>Thigh",
          "<Side>Hip", "<s>Hip"}},
        {"shin",
         {"<Side>Leg", "<Side>LowerLeg", "<Side>Shin", "<Side>Calf", "Calf_<s>", "Shin_<s>",
          "LowerLeg_<s>", "<s>Shin", "<s>Calf", "<Side>Knee", "<s>Knee"}},
        {"foot", {"<Side>Foot", "Foot_<s>", "<s>Foot", "<Side>Ankle", "<s>Ankle"}}}},
  };
  return kSchemes;
}

std::string replace_all(std::string s, std::string_view from, std::string_view to) {
  for (size_t i = s.find(from); i != std::string::npos; i = s.find(from, i + to.size()))
    s.replace(i, from.size(), to);
  return s;
}

std::string expand(std::string_view name, bool left) {
  std::string s(name);
  s = replace_all(std::move(s), "<Side>", left ? "Left" : "Right");
  return replace_all(std::move(s), "<s>", left ? "l" : "r");
}

// Candidate names (as written) for target link `link` in `scheme`; empty if it has none.
std::vector<std::string> candidates(const Scheme& scheme, std::string_view link) {
  std::string_view base = link;
  bool left = true;
  if (link.ends_with("_l") || link.ends_with("_r")) {
    base = link.substr(0, link.size() - 2);
    left = link.ends_with("_l");
  }
  for (const SchemeLink& l : scheme.links) {
    if (base != l.link)
      continue;
    const bool sided = base != link;
    std::vector<std::string> out;
    for (const char* n : l.names) {
      const bool templated = std::string_view(n).find('<') != std::string_view::npos;
      if (templated != sided)
        continue;
      out.push_back(expand(n, left));
    }
    return out;
  }
  return {};
}

}  // namespace

// Lower case, without a namespace ("mixamorig:", "Character1:"), a "mixamorig" or "Bip01 "
// prefix, and separators (space, '_', '-', ':', '.').
std::string normalize_joint_name(std::string_view raw) {
  const size_t colon = raw.rfind(':');
  if (colon != std::string_view::npos && colon + 1 < raw.size())
    raw.remove_prefix(colon + 1);
  std::string s;
  for (char c : raw)
    s += io::ascii_lower(c);
  if (s.starts_with("mixamorig") && s.size() > 9)
    s.erase(0, 9);
  if (s.starts_with("bip")) {
    size_t i = 3;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9')
      ++i;
    if (i > 3 && i + 1 < s.size() && (s[i] == ' ' || s[i] == '_' || s[i] == '-'))
      s.erase(0, i + 1);
  }
  std::string out;
  for (char c : s)
    if (c != ' ' && c != '_' && c != '-' && c != ':' && c != '.' && !io::is_bvh_space(c))
      out += c;
  return out;
}

// ---------------------------------------------------------------------------------------------
// BvhMotion

namespace {

Matrix3d gram_schmidt(const Vector3d& primary, const Vector3d& secondary) {
  const Vector3d p = primary.normalized();
  const Vector3d s = (secondary - secondary.dot(p) * p).normalized();
  Matrix3d f;
  f.col(0) = p;
  f.col(1) = s;
  f.col(2) = p.cross(s);
  return f;
}

bool is_descendant(const io::BvhClip& clip, int k, int j) {
  for (; k >= 0; k = clip.joints[k].parent)
    if (k == j)
      return true;
  return false;
}

}  // namespace

// Long as one piece: its sections (---) fill the members in order, each from the ones before.
BvhMotion::BvhMotion(io::BvhClip clip, core::Skeleton target, BvhOptions options)
    : clip_(std::move(clip)), target_(std::move(target)), options_(std::move(options)) {
  target_.validate();
  io::check_clip(clip_);
  const std::string what = clip_.name.empty() ? std::string("BVH") : clip_.name;
  if (clip_.frame_count < 1)
    throw Error(what + ": the clip has no frames");
  if (!(clip_.frame_time_s > 0) || !std::isfinite(clip_.frame_time_s))
    throw Error(what + ": the frame time is not positive");
  unit_ = options_.unit == io::BvhUnit::kAuto ? io::detect_unit(clip_) : options_.unit;
  const double metres = io::metres_per_unit(unit_);
  const int nj = static_cast<int>(clip_.joints.size());
  const int nl = target_.size();

  // --- Name mapping
  std::unordered_map<std::string, int> by_name;
  for (int j = 0; j < nj; ++j)
    by_name.emplace(normalize_joint_name(clip_.joints[j].name), j);
  auto has = [&](const char* n) { return by_name.count(normalize_joint_name(n)) > 0; };
  static constexpr const char* kRequired[] = {"pelvis",      "thigh_l",   "thigh_r",
                                              "shin_l",      "shin_r",    "upper_arm_l",
                                              "upper_arm_r", "forearm_l", "forearm_r"};
  // Missing required links of a mapping (names), "head or neck" included.
  auto missing_links = [&](const std::vector<int>& m) {
    std::vector<std::string> missing;
    for (int l = 0; l < nl; ++l) {
      const std::string& n = target_.links[l].name;
      const bool required =
          l == 0 || std::find(std::begin(kRequired), std::end(kRequired), n) != std::end(kRequired);
      if (required && m[l] < 0)
        missing.push_back(n);
    }
    const int head = target_.find("head"), neck = target_.find("neck");
    if ((head >= 0 || neck >= 0) && (head < 0 || m[head] < 0) && (neck < 0 || m[neck] < 0))
      missing.push_back("head or neck");
    return missing;
  };
  std::vector<std::string> best_missing;
  bool found = false;
  for (const Scheme& scheme : schemes()) {
    if (!std::all_of(scheme.all_of.begin(), scheme.all_of.end(), has))
      continue;
    if (!scheme.any_of.empty() && std::none_of(scheme.any_of.begin(), scheme.any_of.end(), has))
      continue;
    std::vector<int> m(nl, -1);
    std::vector<bool> used(nj, false);
    for (int l = 0; l < nl; ++l) {
      for (const std::string& c : candidates(scheme, target_.links[l].name)) {
        const auto it = by_name.find(normalize_joint_name(c));
        if (it != by_name.end() && !used[it->second]) {
          m[l] = it->second;
          used[it->second] = true;
          break;
        }
      }
    }
    std::vector<std::string> missing = missing_links(m);
    if (missing.empty()) {
      scheme_ = scheme.name;
      mapping_ = std::move(m);
      found = true;
      break;
    }
    if (best_missing.empty() || missing.size() < best_missing.size())
      best_missing = std::move(missing);
  }
  if (!found) {
    std::string message = what + ": cannot map the BVH skeleton onto the target, no joint for ";
    for (size_t i = 0; i < best_missing.size(); ++i) {
      const std::string& link = best_missing[i];
      message += (i ? "; " : "") + link + " (tried ";
      std::vector<std::string> tried;
      const std::vector<std::string> links = link == "head or neck"
                                                 ? std::vector<std::string>{"head", "neck"}
                                                 : std::vector<std::string>{link};
      for (const std::string& l : links)
        for (const Scheme& s : schemes())
          for (const std::string& c : candidates(s, l))
            if (std::find(tried.begin(), tried.end(), c) == tried.end())
              tried.push_back(c);
      for (size_t k = 0; k < tried.size(); ++k)
        message += (k ? ", " : "") + tried[k];
      message += ")";
    }
    message += ". The file's joints are: ";
    for (int j = 0; j < nj; ++j)
      message += (j ? ", " : "") + clip_.joints[j].name;
    message += " (known naming schemes: docs/bvh.md)";
    throw Error(message);
  }

  // --- Rest pose of the BVH skeleton (rest global rotations are the identity)
  const std::vector<Eigen::Isometry3d> rest = io::bvh_transforms(clip_, nullptr);
  const double rest_height = io::rest_height_and_lowest(clip_).first;
  const double eps = 1e-4 * std::max(rest_height, 1e-12);
  std::vector<int> first_child(nj, -1);
  for (int j = nj - 1; j > 0; --j)
    first_child[clip_.joints[j].parent] = j;
  auto position = [&](int j) -> Vector3d { return rest[j].translation(); };
  // A link's tip in the BVH: joint `joint`, or its End Site.
  struct Tip {
    int joint = -1;
    bool end_site = false;
    Vector3d at(const io::BvhClip& c, const std::vector<Eigen::Isometry3d>& g) const {
      return end_site ? Vector3d(g[joint] * *c.joints[joint].end_site) : g[joint].translation();
    }
  };
  // From joint k down its first children: the first point far enough from joint j.
  auto tip_from = [&](int k, int j) -> std::optional<Tip> {
    while (true) {
      if ((position(k) - position(j)).norm() > eps)
        return Tip{k, false};
      if (first_child[k] >= 0) {
        k = first_child[k];
        continue;
      }
      if (clip_.joints[k].end_site && (Tip{k, true}.at(clip_, rest) - position(j)).norm() > eps)
        return Tip{k, true};
      return std::nullopt;
    }
  };

  // --- Facing: the BVH rest pose's forward, from its hips
  const Vector3d up = Vector3d::UnitY(), forward = Vector3d::UnitZ();
  Vector3d bvh_forward = forward;
  static constexpr std::pair<const char*, const char*> kSides[] = {{"thigh_l", "thigh_r"},
                                                                   {"upper_arm_l", "upper_arm_r"}};
  for (const auto& [left, right] : kSides) {
    const int l = target_.find(left), r = target_.find(right);
    if (l < 0 || r < 0 || mapping_[l] < 0 || mapping_[r] < 0)
      continue;
    Vector3d lateral = position(mapping_[l]) - position(mapping_[r]);
    lateral.y() = 0;
    if (lateral.norm() <= eps)
      continue;
    bvh_forward = lateral.normalized().cross(up).normalized();
    break;
  }
  facing_ = Quaterniond(Eigen::AngleAxisd(-std::atan2(bvh_forward.x(), bvh_forward.z()), up));

  // --- Rest alignment per mapped link
  alignment_.assign(nl, Quaterniond::Identity());
  std::vector<std::optional<Tip>> tips(nl);
  for (int l = 0; l < nl; ++l) {
    const int j = mapping_[l];
    if (j < 0)
      continue;
    std::optional<Tip>& tip = tips[l];
    for (int c = l + 1; c < nl && !tip; ++c) {
      const int k = mapping_[c];
      if (target_.links[c].parent != l || k < 0 || k == j || !is_descendant(clip_, k, j))
        continue;
      tip = tip_from(k, j);
    }
    if (!tip)
      tip = tip_from(j, j);
    if (!tip) {
      alignment_[l] = facing_.conjugate();  // no direction: keep the target's rest orientation
      continue;
    }
    const Vector3d bvh_axis = (tip->at(clip_, rest) - position(j)).normalized();
    const Vector3d target_axis = target_.links[l].axis_rest();
    const bool along_forward =
        std::abs(target_axis.dot(forward)) > 0.9 || std::abs(bvh_axis.dot(bvh_forward)) > 0.9;
    const Matrix3d f_bvh = gram_schmidt(bvh_axis, along_forward ? up : bvh_forward);
    const Matrix3d f_target = gram_schmidt(target_axis, along_forward ? up : forward);
    alignment_[l] = Quaterniond(Matrix3d(f_bvh * f_target.transpose())).normalized();
  }

  // --- T-pose: frame 0 with every non-root rotation channel at zero (mod 360)
  first_frame_ = 0;
  if (options_.skip_t_pose && clip_.frame_count > 1) {
    std::vector<int> rotation_channels;
    for (int j = 1; j < nj; ++j)
      for (size_t k = 0; k < clip_.joints[j].channels.size(); ++k)
        if (io::is_rotation(clip_.joints[j].channels[k]))
          rotation_channels.push_back(clip_.joints[j].first_channel + static_cast<int>(k));
    const double* f0 = clip_.values.data();
    const bool zero = std::all_of(rotation_channels.begin(), rotation_channels.end(), [&](int c) {
      return std::abs(std::remainder(f0[c], 360.0)) <= 1;
    });
    bool moves = false;
    for (int f = 1; f < clip_.frame_count && zero && !moves; ++f) {
      const double* v = f0 + static_cast<size_t>(f) * clip_.channel_count;
      for (int c : rotation_channels)
        if (std::abs(std::remainder(v[c] - f0[c], 360.0)) > 10) {
          moves = true;
          break;
        }
    }
    if (!rotation_channels.empty() && zero && moves)
      first_frame_ = 1;
  }

  // --- Per-frame globals and root positions
  const int root_joint = mapping_[0];
  const int nf = clip_.frame_count;
  frame_globals_.resize(static_cast<size_t>(nf) * nl);
  frame_root_.resize(nf);
  std::vector<Vector3d> bvh_root(nf);
  // The lowest of the BVH points the target follows (mapped joints and their tips), file units.
  auto bvh_low_of = [&](const std::vector<Eigen::Isometry3d>& g) {
    double low = std::numeric_limits<double>::infinity();
    for (int l = 0; l < nl; ++l) {
      if (mapping_[l] < 0)
        continue;
      low = std::min(low, g[mapping_[l]].translation().y());
      if (tips[l])
        low = std::min(low, tips[l]->at(clip_, g).y());
    }
    return low;
  };
  std::vector<double> bvh_low(nf);
  for (int f = 0; f < nf; ++f) {
    const std::vector<Eigen::Isometry3d> g = io::bvh_transforms(
        clip_, clip_.values.data() + static_cast<size_t>(f) * clip_.channel_count);
    Quaterniond* out = frame_globals_.data() + static_cast<size_t>(f) * nl;
    for (int l = 0; l < nl; ++l) {
      const int j = mapping_[l];
      out[l] = j >= 0 ? (facing_ * Quaterniond(g[j].linear()) * alignment_[l]).normalized()
                      : out[target_.links[l].parent];
    }
    bvh_root[f] = g[root_joint].translation();
    bvh_low[f] = bvh_low_of(g);
  }
  // The BVH floor: the height those points are at or below in a tenth of the frames (T-pose
  // excluded). A low percentile rather than the minimum, so that a toe dipping in a few frames
  // does not lift the whole clip; robust to jumps (most frames have a foot down).
  std::vector<double> lows(bvh_low.begin() + first_frame_, bvh_low.end());
  const auto tenth = lows.begin() + static_cast<std::ptrdiff_t>(lows.size() / 10);
  std::nth_element(lows.begin(), tenth, lows.end());
  const double floor = *tenth;
  // The target's lowest point (joints and tips) relative to its root, for a pose.
  const Vector3d target_root_rest = target_.links[0].joint_rest_m;
  auto target_low = [&](const std::vector<Quaterniond>& global) {
    core::Pose pose;
    pose.root_position_m = target_root_rest;
    pose.local_rotations = core::local_from_global(target_, global);
    const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(target_, pose);
    double low = std::numeric_limits<double>::infinity();
    for (int l = 0; l < nl; ++l)
      low = std::min({low, (t[l] * target_.links[l].joint_rest_m).y(),
                      (t[l] * target_.links[l].tip_rest_m).y()});
    return low - target_root_rest.y();
  };
  const double target_rest_low =
      target_root_rest.y() + target_low(std::vector<Quaterniond>(nl, Quaterniond::Identity()));
  // Heights above the floor scale with the root's rest height above the lowest rest point.
  const double rest_root_height = position(root_joint).y() - bvh_low_of(rest);
  const double target_root_height = target_root_rest.y() - target_rest_low;
  const double scale = rest_root_height > eps && target_root_height > 0
                           ? target_root_height / rest_root_height
                           : metres;
  std::vector<Quaterniond> global(nl);
  for (int f = 0; f < nf; ++f) {
    Vector3d d = (bvh_root[f] - bvh_root[first_frame_]) * metres;
    d.y() = 0;
    d = facing_ * d;
    const Quaterniond* q = frame_globals_.data() + static_cast<size_t>(f) * nl;
    global.assign(q, q + nl);
    // The target's lowest point is as high above its floor (its rest lowest point) as the BVH
    // skeleton's is above the BVH floor, scaled: feet on the floor stay on the floor.
    const double y = target_rest_low + (bvh_low[f] - floor) * scale - target_low(global);
    frame_root_[f] = Vector3d(d.x() + options_.start_xz_m.x(), y, d.z() + options_.start_xz_m.y());
  }
  if (options_.centre_path && nf > first_frame_) {
    Vector3d lo = frame_root_[first_frame_], hi = lo;
    for (int f = first_frame_; f < nf; ++f) {
      lo = lo.cwiseMin(frame_root_[f]);
      hi = hi.cwiseMax(frame_root_[f]);
    }
    Vector3d centre = 0.5 * (lo + hi);
    centre.y() = 0;
    const Vector3d target(options_.start_xz_m.x(), 0, options_.start_xz_m.y());
    // A walk longer than the capture area is shortened about its middle, so that the
    // performer stays inside the workspace instead of walking into a camera.
    const double extent = std::max(hi.x() - lo.x(), hi.z() - lo.z());
    path_scale_ =
        options_.max_path_m > 0 && extent > options_.max_path_m ? options_.max_path_m / extent : 1;
    for (Vector3d& r : frame_root_) {
      const Vector3d d = r - centre;
      r = Vector3d(target.x() + d.x() * path_scale_, r.y(), target.z() + d.z() * path_scale_);
    }
  }
}

core::Pose BvhMotion::pose_at(double t_s) const {
  const int nl = target_.size();
  const int last = clip_.frame_count - 1;
  double u = first_frame_ + (std::isnan(t_s) ? 0.0 : t_s / clip_.frame_time_s);
  u = std::clamp(u, static_cast<double>(first_frame_), static_cast<double>(last));
  const int i0 = std::min(static_cast<int>(std::floor(u)), last);
  const int i1 = std::min(i0 + 1, last);
  const double w = u - i0;
  std::vector<Quaterniond> global(nl);
  const Quaterniond* a = frame_globals_.data() + static_cast<size_t>(i0) * nl;
  const Quaterniond* b = frame_globals_.data() + static_cast<size_t>(i1) * nl;
  for (int l = 0; l < nl; ++l)
    global[l] = w == 0 ? a[l] : a[l].slerp(w, b[l]).normalized();
  core::Pose pose;
  pose.local_rotations = core::local_from_global(target_, global);
  pose.root_position_m = (1 - w) * frame_root_[i0] + w * frame_root_[i1];
  return pose;
}

std::optional<double> BvhMotion::duration_s() const {
  return (clip_.frame_count - 1 - first_frame_) * clip_.frame_time_s;
}

}  // namespace ti::studio
