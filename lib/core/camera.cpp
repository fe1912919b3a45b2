#include "camera.h"

#include <Eigen/LU>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

namespace ti::core {

bool is_rotation(const Eigen::Matrix3d& r, double tolerance) {
  if (!r.allFinite())
    return false;
  const double orthogonality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tolerance && std::abs(r.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d Camera::camera_matrix() const {
  Eigen::Matrix3d k;
  k << intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d Camera::world_to_camera(const Eigen::Vector3d& world_m) const {
  return extrinsics.rotation.transpose() * (world_m - extrinsics.translation_m);
}

Eigen::Vector3d Camera::camera_to_world(const Eigen::Vector3d& camera_m) const {
  return extrinsics.rotation * camera_m + extrinsics.translation_m;
}

Eigen::Vector2d Camera::distort_normalised(const Eigen::Vector2d& xy) const {
  const Distortion& d = distortion;
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double xd = x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y;
  return {xd, yd};
}

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& world_m) const {
  const Eigen::Vector3d c = world_to_camera(world_m);
  if (!(c.z() > 0))
    return std::nullopt;
  const Eigen::Vector2d d = distort_normalised({c.x() / c.z(), c.y() / c.z()});
  return Eigen::Vector2d(intrinsics.fx * d.x() + intrinsics.cx,
                         intrinsics.fy * d.y() + intrinsics.cy);
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& pixel) const {
  if (distortion.is_zero())
    return pixel;
  const cv::Matx33d k(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1);
  const auto coeffs = distortion.coefficients();
  const std::vector<cv::Point2d> src{{pixel.x(), pixel.y()}};
  std::vector<cv::Point2d> dst;
  // OpenCV's default stops after 5 iterations, which leaves sub-pixel errors near the corners;
  // iterate to convergence instead.
  cv::undistortPoints(
      src, dst, k, cv::Mat(1, 5, CV_64F, const_cast<double*>(coeffs.data())), cv::noArray(), k,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  return {dst[0].x, dst[0].y};
}

Eigen::Vector3d Camera::unproject(const Eigen::Vector2d& pixel, double depth_m) const {
  const Eigen::Vector2d ideal = undistort(pixel);
  const double x = (ideal.x() - intrinsics.cx) / intrinsics.fx;
  const double y = (ideal.y() - intrinsics.cy) / intrinsics.fy;
  return camera_to_world({x * depth_m, y * depth_m, depth_m});
}

bool Camera::in_image(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 &&
         pixel.y() < height - 0.5;
}

}  // namespace ti::core
