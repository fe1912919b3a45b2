// Back-projection of one cluster's depth map (core::RgbdFrame) into world points.
//
// A depth pixel (u, v) with depth z (millimetres along the reference camera's optical axis) is
// the world point  t + z * d(u, v),  where t is the camera centre and d(u, v) = R (x, y, 1) the
// world direction of the pixel's undistorted normalised coordinates (x, y). The directions are
// computed once per calibration (with the lens distortion undone exactly, camera.h), so a frame
// costs one multiply-add per coordinate and pixel with depth.
//
// Thread-safety: immutable after construction; append() is reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "core/rgbd_frame.h"

namespace ti::fusion {

// An axis-aligned box in the world frame, metres; a point is inside when min <= p <= max.
struct CropBox {
  Eigen::Vector3f min_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f max_m = Eigen::Vector3f::Zero();
  bool contains(const Eigen::Vector3f& p) const {
    return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all();
  }
  friend bool operator==(const CropBox&, const CropBox&) = default;
};

struct BackProjectionCounts {
  std::size_t depth_pixels = 0;  // pixels with depth
  std::size_t cropped = 0;       // of which outside the crop box
};

class BackProjection {
 public:
  // `camera` is the cluster's reference camera (the depth map's own grid). Throws core::Error for
  // an empty image size.
  explicit BackProjection(const core::Camera& camera);

  const core::Camera& camera() const { return camera_; }

  // Appends the points of every pixel with depth (inside `crop`, when given) to `out`, coloured
  // from frame.colour, and labelled `cluster` when `out` has a cluster array. Throws core::Error
  // when the frame's size is not the camera's.
  BackProjectionCounts append(const core::RgbdFrame& frame, std::uint8_t cluster,
                              const std::optional<CropBox>& crop, core::PointCloud& out) const;

 private:
  core::Camera camera_;
  Eigen::Vector3f origin_;
  std::vector<float> directions_;  // 3 floats per pixel, row-major
};

}  // namespace ti::fusion
