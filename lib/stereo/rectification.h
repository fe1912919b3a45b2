// Common rectification of a camera triplet (reference, second, third), for multi-baseline
// matching in the reference camera's depth space.
//
// The three rectified cameras share one orientation and one pinhole camera matrix (no
// distortion). Their image plane is parallel to the plane through the three optical centres,
// and the rectified x axis points along the reference -> second baseline. Then a point at depth
// Z in the rectified reference frame appears in rectified camera j displaced by
//
//     delta_j = -(f / Z) * (offset_j.x, offset_j.y)        (pixels)
//
// where offset_j is camera j's centre in the rectified reference frame (its z is 0): the shift
// is linear in inverse depth and has a fixed direction per camera. The second camera's shift is
// horizontal; the third's has any direction the rig gives it (vertical for an L-shaped triplet,
// horizontal for a collinear one such as Middlebury's). When the centres are collinear, the image
// plane is the one containing the baseline closest to the reference camera's own.
//
// The rectified image is large enough to hold the reference camera's whole undistorted view, so
// every reference pixel has a place in it (make_rectified_geometry picks size and principal
// point).
//
// Thread-safety: value types and pure functions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>

#include "core/rig.h"

namespace ti::stereo {

inline constexpr int kTripletSize = 3;  // reference, second, third

struct RectifiedGeometry {
  int width = 0, height = 0;     // rectified image size, pixels
  double f = 0, cx = 0, cy = 0;  // shared pinhole matrix, pixels
  Eigen::Matrix3d rotation;      // rectified camera -> world (all three cameras)
  Eigen::Vector3d reference_m;   // reference camera centre, world frame
  // Camera centres relative to the reference, rectified frame (z = 0 to rounding). [0] is 0.
  std::array<Eigen::Vector3d, kTripletSize> offset_m;

  // Shift of camera j's image point, in pixels, for inverse depth w (1/m) along the rectified z.
  Eigen::Vector2d shift_px(int j, double inverse_depth) const {
    return -f * inverse_depth * offset_m[j].head<2>();
  }
  // The longest baseline in pixels x metres (f * |offset|), which sets the step of inverse depth.
  double max_baseline_px_m() const;
};

// Throws core::Error when the triplet cannot be rectified: coincident centres, or a plane
// through the centres that makes more than 45 degrees with the reference camera's image plane.
RectifiedGeometry make_rectified_geometry(const core::Cluster& cluster);

// Look-up tables for cv::remap from each original camera image to its rectified image, and from
// the reference camera's original pixels into the rectified grid.
struct RectificationMaps {
  // Per camera j: fixed-point maps (CV_16SC2 + CV_16UC1) for cv::remap, and the rectified pixels
  // that see inside the original image (CV_8U, 255 = inside).
  std::array<cv::Mat, kTripletSize> map1, map2, valid;
  // Reference camera original pixel (x, y) -> rectified (u, v): CV_32FC2, original size.
  cv::Mat reference_to_rectified;
  // Reference z of a point at rectified inverse depth w seen by original pixel (x, y) is
  // depth_factor(x, y) / w; CV_32F, original size.
  cv::Mat depth_factor;
};

RectificationMaps make_rectification_maps(const core::Cluster& cluster,
                                          const RectifiedGeometry& geometry);

// The role of triplet camera j (0 reference, 1 second, 2 third).
inline core::CameraRole triplet_role(int j) {
  return core::kCameraRoles[j];
}

}  // namespace ti::stereo
