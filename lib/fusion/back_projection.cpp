#include "back_projection.h"

#include <opencv2/calib3d.hpp>
#include <string>

#include "core/error.h"

namespace ti::fusion {

BackProjection::BackProjection(const core::Camera& camera) : camera_(camera) {
  const int w = camera.width, h = camera.height;
  if (w <= 0 || h <= 0)
    throw core::Error("back-projection: the camera has no image size (" + std::to_string(w) + "x" +
                      std::to_string(h) + ")");
  const std::size_t n = std::size_t(w) * std::size_t(h);
  std::vector<cv::Point2d> pixels(n), ideal;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      pixels[std::size_t(v) * w + u] = {double(u), double(v)};
  const core::Intrinsics& k = camera.intrinsics;
  if (camera.distortion.is_zero()) {
    ideal.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      ideal[i] = {(pixels[i].x - k.cx) / k.fx, (pixels[i].y - k.cy) / k.fy};
  } else {
    // Normalised ideal coordinates, iterated to convergence as Camera::undistort() does.
    const cv::Matx33d km(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    auto coeffs = camera.distortion.coefficients();
    cv::undistortPoints(
        pixels, ideal, km, cv::Mat(1, 5, CV_64F, coeffs.data()), cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  }
  const Eigen::Matrix3d& r = camera.extrinsics.rotation;
  origin_ = camera.extrinsics.translation_m.cast<float>();
  directions_.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    // Millimetres to metres folded into the direction.
    const Eigen::Vector3d d = r * Eigen::Vector3d(ideal[i].x, ideal[i].y, 1.0) * 1e-3;
    directions_[3 * i] = float(d.x());
    directions_[3 * i + 1] = float(d.y());
    directions_[3 * i + 2] = float(d.z());
  }
}

BackProjectionCounts BackProjection::append(const core::RgbdFrame& frame, std::uint8_t cluster,
                                            const std::optional<CropBox>& crop,
                                            core::PointCloud& out) const {
  frame.validate();
  if (frame.width() != camera_.width || frame.height() != camera_.height)
    throw core::Error("back-projection: a " + std::to_string(frame.width()) + "x" +
                      std::to_string(frame.height()) + " frame for a camera calibrated at " +
                      std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
  BackProjectionCounts counts;
  const int w = frame.width(), h = frame.height();
  // Count first, so that the arrays grow once.
  std::size_t valid = 0;
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* z = frame.depth_mm.ptr<std::uint16_t>(v);
    for (int u = 0; u < w; ++u)
      valid += z[u] != 0;
  }
  counts.depth_pixels = valid;
  const std::size_t first = out.size();
  out.resize(first + valid);
  float* xyz = out.xyz().data() + 3 * first;
  std::uint8_t* rgb = out.rgb().data() + 3 * first;
  const bool label = out.has_cluster();
  std::uint8_t* labels = label ? out.clusters().data() + first : nullptr;
  const Eigen::Vector3f lo = crop ? crop->min_m : Eigen::Vector3f::Zero();
  const Eigen::Vector3f hi = crop ? crop->max_m : Eigen::Vector3f::Zero();
  const bool cropping = crop.has_value();
  std::size_t k = 0;
  for (int v = 0; v < h; ++v) {
    const std::uint16_t* zrow = frame.depth_mm.ptr<std::uint16_t>(v);
    const std::uint8_t* crow = frame.colour.ptr<std::uint8_t>(v);
    const float* drow = directions_.data() + 3 * std::size_t(v) * w;
    for (int u = 0; u < w; ++u) {
      if (zrow[u] == 0)
        continue;
      const float z = float(zrow[u]);
      const float* d = drow + 3 * u;
      const float x = origin_.x() + z * d[0];
      const float y = origin_.y() + z * d[1];
      const float zz = origin_.z() + z * d[2];
      if (cropping && !(x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y() && zz >= lo.z() &&
                        zz <= hi.z())) {
        ++counts.cropped;
        continue;
      }
      xyz[3 * k] = x;
      xyz[3 * k + 1] = y;
      xyz[3 * k + 2] = zz;
      rgb[3 * k] = crow[3 * u];
      rgb[3 * k + 1] = crow[3 * u + 1];
      rgb[3 * k + 2] = crow[3 * u + 2];
      if (label)
        labels[k] = cluster;
      ++k;
    }
  }
  out.resize(first + k);
  return counts;
}

}  // namespace ti::fusion
