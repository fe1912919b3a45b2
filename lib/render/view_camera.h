// A virtual camera for looking at the performer: it orbits a target point at a distance, at an
// azimuth about the world's vertical axis (y up) and an elevation above the horizontal, and is an
// ideal pinhole with a vertical field of view. project() maps world points to pixels of an image
// of a given size (OpenCV's convention: x right, y down, depth along the viewing direction).
//
// Thread-safety: plain values.
#pragma once

#include <Eigen/Core>
#include <array>

namespace ti::render {

struct ViewCamera {
  // Azimuth 0 looks from +z towards -z; positive azimuths turn the eye towards +x.
  double azimuth_deg = 0;
  double elevation_deg = 10;
  double distance_m = 3.2;  // eye to target
  double fov_deg = 45;      // vertical field of view
  Eigen::Vector3d target_m{0, 0.9, 0};
  friend bool operator==(const ViewCamera&, const ViewCamera&) = default;
};

// The eye's position in the world.
Eigen::Vector3d eye_position(const ViewCamera& camera);

// The camera at an image size. Throws core::Error for a size that is not positive, a field of
// view outside (0, 180) degrees, a distance that is not positive, or non-finite angles.
class Projector {
 public:
  Projector(const ViewCamera& camera, int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  double focal_px() const { return focal_; }

  // World point -> camera frame (x right, y down, z forward).
  Eigen::Vector3d to_camera(const Eigen::Vector3d& world_m) const {
    return rotation_ * (world_m - eye_);
  }
  // Camera-frame point -> pixel (continuous; pixel (0, 0)'s centre is at (0.5, 0.5)). Only
  // meaningful for z > 0.
  Eigen::Vector2d to_pixel(const Eigen::Vector3d& camera_m) const {
    return {cx_ + focal_ * camera_m.x() / camera_m.z(), cy_ + focal_ * camera_m.y() / camera_m.z()};
  }

 private:
  int width_, height_;
  double focal_, cx_, cy_;
  Eigen::Matrix3d rotation_;  // rows: right, down, forward in world coordinates
  Eigen::Vector3d eye_;
};

// Six views 60 degrees apart in azimuth around the vertical axis, starting at `base`'s azimuth
// (the quality measure of the original method: docs/metrics.md).
std::array<ViewCamera, 6> six_views(const ViewCamera& base = {});

}  // namespace ti::render
