#include "view_camera.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace ti::render {
namespace {

double radians(double degrees) {
  return degrees * std::numbers::pi / 180;
}

}  // namespace

Eigen::Vector3d eye_position(const ViewCamera& c) {
  const double az = radians(c.azimuth_deg), el = radians(c.elevation_deg);
  return c.target_m + c.distance_m * Eigen::Vector3d(std::cos(el) * std::sin(az), std::sin(el),
                                                     std::cos(el) * std::cos(az));
}

Projector::Projector(const ViewCamera& c, int width, int height) : width_(width), height_(height) {
  if (width <= 0 || height <= 0)
    throw core::Error("render: the image size must be positive, not " + std::to_string(width) +
                      "x" + std::to_string(height));
  if (!(c.fov_deg > 0 && c.fov_deg < 180))
    throw core::Error("render: the field of view must lie between 0 and 180 degrees");
  if (!(c.distance_m > 0) || !std::isfinite(c.distance_m))
    throw core::Error("render: the camera distance must be a positive number of metres");
  if (!std::isfinite(c.azimuth_deg) || !std::isfinite(c.elevation_deg) || !c.target_m.allFinite())
    throw core::Error("render: the camera's angles and target must be finite numbers");
  focal_ = 0.5 * height / std::tan(0.5 * radians(c.fov_deg));
  cx_ = 0.5 * width;
  cy_ = 0.5 * height;
  eye_ = eye_position(c);
  const Eigen::Vector3d forward = (c.target_m - eye_).normalized();
  // Straight up or down, the world's -z gives the image's up direction instead of y.
  const Eigen::Vector3d up =
      std::abs(forward.y()) > 1 - 1e-9 ? Eigen::Vector3d(0, 0, -1) : Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d right = forward.cross(up).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  rotation_.row(0) = right;
  rotation_.row(1) = down;
  rotation_.row(2) = forward;
}

std::array<ViewCamera, 6> six_views(const ViewCamera& base) {
  std::array<ViewCamera, 6> v;
  for (int i = 0; i < 6; ++i) {
    v[i] = base;
    v[i].azimuth_deg = base.azimuth_deg + 60.0 * i;
  }
  return v;
}

}  // namespace ti::render
