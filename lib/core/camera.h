// A calibrated camera: pinhole intrinsics, OpenCV radial-tangential distortion and a pose.
//
// Frames and conventions
// - Camera frame: OpenCV's (x right, y down, z forward along the optical axis), metres.
// - World frame: metres, y up (the studio floor is y = 0).
// - Extrinsics map camera to world: X_world = rotation * X_camera + translation_m, so
//   translation_m is the camera centre in world coordinates.
// - Pixel (0, 0) is the centre of the top-left pixel (OpenCV's convention).
// - Distortion is OpenCV's five-coefficient model (k1, k2, p1, p2, k3) applied to normalised
//   coordinates x = X/Z, y = Y/Z.
//
// Thread-safety: a value type; all member functions are const and reentrant.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

namespace ti::core {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  friend bool operator==(const Intrinsics&, const Intrinsics&) = default;
};

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
  std::array<double, 5> coefficients() const { return {k1, k2, p1, p2, k3}; }
  friend bool operator==(const Distortion&, const Distortion&) = default;
};

struct Extrinsics {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   // camera -> world
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();  // camera centre, world frame
  friend bool operator==(const Extrinsics& a, const Extrinsics& b) {
    return a.rotation == b.rotation && a.translation_m == b.translation_m;
  }
};

// True when r is orthonormal with determinant +1 to within `tolerance` (max abs element error of
// r^T r - I, and |det - 1|).
bool is_rotation(const Eigen::Matrix3d& r, double tolerance = 1e-6);

class Camera {
 public:
  int width = 0, height = 0;  // pixels
  Intrinsics intrinsics;
  Distortion distortion;
  Extrinsics extrinsics;

  Eigen::Matrix3d camera_matrix() const;

  Eigen::Vector3d world_to_camera(const Eigen::Vector3d& world_m) const;
  Eigen::Vector3d camera_to_world(const Eigen::Vector3d& camera_m) const;

  // Applies the distortion model to normalised coordinates.
  Eigen::Vector2d distort_normalised(const Eigen::Vector2d& xy) const;

  // World point -> distorted pixel. nullopt when the point is not in front of the camera
  // (z <= 0 in the camera frame). The pixel may lie outside the image; see in_image().
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world_m) const;

  // Distorted pixel -> ideal (undistorted) pixel with the same intrinsics.
  Eigen::Vector2d undistort(const Eigen::Vector2d& pixel) const;

  // Distorted pixel and depth along the optical axis (camera z, metres) -> world point.
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel, double depth_m) const;

  bool in_image(const Eigen::Vector2d& pixel) const;

  friend bool operator==(const Camera&, const Camera&) = default;
};

}  // namespace ti::core
