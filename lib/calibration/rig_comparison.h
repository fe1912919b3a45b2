// How far a calibrated rig is from another one (the studio's true rig, or an earlier
// calibration): per camera, the distance between camera centres, the angle between
// orientations, and the lens differences; both as written (the world frames as each defines it)
// and after the rigid motion that best aligns the centres (the rig's own shape, whatever its
// world frame).
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/rig.h"

namespace ti::calibration {

struct CameraDifference {
  int cluster = 0;
  core::CameraRole role = core::CameraRole::kReference;
  double centre_mm = 0, angle_deg = 0;                  // as written
  double aligned_centre_mm = 0, aligned_angle_deg = 0;  // after the alignment
  double focal_percent = 0;                             // max of |dfx|/fx and |dfy|/fy
  double principal_px = 0;                              // |d(cx, cy)|
};

struct RigDifference {
  std::vector<CameraDifference> cameras;                        // cameras of `a` that `b` also has
  Eigen::Isometry3d alignment = Eigen::Isometry3d::Identity();  // a's world -> b's world
  double max_centre_mm = 0, max_angle_deg = 0;
  double max_aligned_centre_mm = 0, max_aligned_angle_deg = 0;
  double median_aligned_centre_mm = 0, median_aligned_angle_deg = 0;
  double max_focal_percent = 0, max_principal_px = 0;
};

// Throws core::Error when the rigs share fewer than three cameras.
RigDifference compare_rigs(const core::Rig& a, const core::Rig& b);

}  // namespace ti::calibration
