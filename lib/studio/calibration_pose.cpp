#include "calibration_pose.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::studio {

std::optional<CalibrationPose> calibration_pose_from_name(std::string_view name) {
  if (name == "none")
    return CalibrationPose::kNone;
  if (name == "t-pose")
    return CalibrationPose::kT;
  if (name == "a-pose")
    return CalibrationPose::kA;
  return std::nullopt;
}

std::string_view calibration_pose_name(CalibrationPose pose) {
  switch (pose) {
    case CalibrationPose::kT:
      return "t-pose";
    case CalibrationPose::kA:
      return "a-pose";
    case CalibrationPose::kNone:
      break;
  }
  return "none";
}

core::Pose calibration_pose(const core::Skeleton& s, CalibrationPose kind, const core::Pose& from) {
  if (kind == CalibrationPose::kNone)
    return from;
  // The heading of `from`: its root's forward axis (+z at rest) projected on the floor.
  const Eigen::Vector3d forward = from.local_rotations.at(0) * Eigen::Vector3d::UnitZ();
  const double yaw = std::atan2(forward.x(), forward.z());
  std::vector<Eigen::Quaterniond> global(std::size_t(s.size()), Eigen::Quaterniond::Identity());
  const double c = std::sqrt(0.5);
  for (int side = 0; side < 2; ++side) {
    const std::string sfx = side == 0 ? "_l" : "_r";
    const double sx = side == 0 ? 1.0 : -1.0;  // the performer's left is +x at rest
    const Eigen::Vector3d arm =
        kind == CalibrationPose::kT ? Eigen::Vector3d(sx, 0, 0) : Eigen::Vector3d(sx * c, -c, 0);
    for (const char* name : {"upper_arm", "forearm", "hand"}) {
      const int l = s.require(name + sfx, "calibration pose");
      global[std::size_t(l)] = Eigen::Quaterniond::FromTwoVectors(s.links[l].axis_rest(), arm);
    }
    const int thigh = s.require("thigh" + sfx, "calibration pose");
    const int shin = s.require("shin" + sfx, "calibration pose");
    const int foot = s.require("foot" + sfx, "calibration pose");
    global[std::size_t(thigh)] =
        Eigen::Quaterniond::FromTwoVectors(s.links[thigh].axis_rest(), -Eigen::Vector3d::UnitY());
    global[std::size_t(shin)] =
        Eigen::Quaterniond::FromTwoVectors(s.links[shin].axis_rest(), -Eigen::Vector3d::UnitY());
    global[std::size_t(foot)] = global[std::size_t(shin)];
  }
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));
  for (auto& q : global)
    q = heading * q;
  core::Pose p;
  p.local_rotations = core::local_from_global(s, global);
  p.root_position_m = from.root_position_m;
  p.root_position_m.y() = s.links[0].joint_rest_m.y();  // standing straight
  return p;
}

namespace {

core::Pose blend(const core::Pose& a, const core::Pose& b, double w) {
  core::Pose p;
  p.root_position_m = (1 - w) * a.root_position_m + w * b.root_position_m;
  for (std::size_t i = 0; i < a.local_rotations.size(); ++i)
    p.local_rotations.push_back(a.local_rotations[i].slerp(w, b.local_rotations[i]));
  return p;
}

}  // namespace

CalibrationLeadIn::CalibrationLeadIn(const core::Skeleton& skeleton, CalibrationPose pose,
                                     std::shared_ptr<const Motion> motion, double hold_s,
                                     double blend_s)
    : motion_(std::move(motion)), hold_s_(hold_s), blend_s_(blend_s) {
  if (!(hold_s >= 0) || !(blend_s > 0))
    throw core::Error("calibration lead-in: hold must be >= 0 s and blend > 0 s");
  first_ = motion_->pose_at(0);
  start_ = calibration_pose(skeleton, pose, first_);
}

core::Pose CalibrationLeadIn::pose_at(double t_s) const {
  if (t_s <= hold_s_)
    return start_;
  if (t_s < hold_s_ + blend_s_) {
    const double u = (t_s - hold_s_) / blend_s_;
    return blend(start_, first_, u * u * (3 - 2 * u));  // smooth start and end
  }
  return motion_->pose_at(t_s - hold_s_ - blend_s_);
}

std::optional<double> CalibrationLeadIn::duration_s() const {
  const auto d = motion_->duration_s();
  if (!d)
    return std::nullopt;
  return *d + hold_s_ + blend_s_;
}

}  // namespace ti::studio
