#include "rectification.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/error.h"

namespace ti::stereo {

namespace {

const core::Camera& triplet_camera(const core::Cluster& cluster, int j) {
  return cluster.camera(triplet_role(j));
}

// Normalised undistorted coordinates (x/z, y/z in the camera frame) of the given pixels.
std::vector<cv::Point2d> undistort_normalised(const core::Camera& cam,
                                              const std::vector<cv::Point2d>& pixels) {
  const cv::Matx33d k(cam.intrinsics.fx, 0, cam.intrinsics.cx, 0, cam.intrinsics.fy,
                      cam.intrinsics.cy, 0, 0, 1);
  const auto d = cam.distortion.coefficients();
  std::vector<cv::Point2d> out;
  if (pixels.empty())
    return out;
  cv::undistortPoints(pixels, out, k, std::vector<double>(d.begin(), d.end()), cv::noArray(),
                      cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  return out;
}

}  // namespace

double RectifiedGeometry::max_baseline_px_m() const {
  double b = 0;
  for (int j = 1; j < kTripletSize; ++j)
    b = std::max(b, offset_m[j].head<2>().norm());
  return f * b;
}

// Long as one piece: the rectified frame, the border and the sizes, each from the one before.
RectifiedGeometry make_rectified_geometry(const core::Cluster& cluster) {
  const core::Camera& ref = triplet_camera(cluster, 0);
  const Eigen::Vector3d c0 = ref.extrinsics.translation_m;
  const Eigen::Vector3d b2 = triplet_camera(cluster, 1).extrinsics.translation_m - c0;
  const Eigen::Vector3d b3 = triplet_camera(cluster, 2).extrinsics.translation_m - c0;
  const std::string who = "cluster " + std::to_string(cluster.id) + ": ";
  if (b2.norm() < 1e-6 || b3.norm() < 1e-6)
    throw core::Error(who + "the second or third camera has the reference camera's centre");

  const Eigen::Vector3d ref_x = ref.extrinsics.rotation.col(0);
  const Eigen::Vector3d ref_z = ref.extrinsics.rotation.col(2);
  Eigen::Vector3d x = b2.normalized();
  if (x.dot(ref_x) < 0)
    x = -x;
  // Normal of the plane through the three centres; for (nearly) collinear centres, the plane
  // containing the baseline that is closest to the reference image plane.
  Eigen::Vector3d n = b2.cross(b3);
  if (n.norm() < 1e-3 * b2.norm() * b3.norm())
    n = ref_z - ref_z.dot(x) * x;
  if (n.norm() < 1e-9)
    throw core::Error(who + "the baseline is parallel to the reference camera's optical axis");
  n.normalize();
  if (n.dot(ref_z) < 0)
    n = -n;
  const double tilt = std::acos(std::clamp(n.dot(ref_z), -1.0, 1.0)) * 180 / std::numbers::pi;
  if (tilt > 45)
    throw core::Error(who + "the plane through the three camera centres makes " +
                      std::to_string(int(std::lround(tilt))) +
                      " degrees with the reference image plane (at most 45 can be rectified)");
  const Eigen::Vector3d z = (n - n.dot(x) * x).normalized();
  const Eigen::Vector3d y = z.cross(x);

  RectifiedGeometry g;
  g.rotation.col(0) = x;
  g.rotation.col(1) = y;
  g.rotation.col(2) = z;
  g.reference_m = c0;
  for (int j = 0; j < kTripletSize; ++j)
    g.offset_m[j] =
        g.rotation.transpose() * (triplet_camera(cluster, j).extrinsics.translation_m - c0);

  double f = 0;
  for (int j = 0; j < kTripletSize; ++j)
    f += triplet_camera(cluster, j).intrinsics.fx + triplet_camera(cluster, j).intrinsics.fy;
  g.f = f / (2 * kTripletSize);

  // The reference camera's undistorted border, seen from the rectified orientation.
  std::vector<cv::Point2d> border;
  for (int i = 0; i < ref.width; ++i) {
    border.emplace_back(i, 0);
    border.emplace_back(i, ref.height - 1);
  }
  for (int i = 0; i < ref.height; ++i) {
    border.emplace_back(0, i);
    border.emplace_back(ref.width - 1, i);
  }
  const Eigen::Matrix3d to_rect = g.rotation.transpose() * ref.extrinsics.rotation;
  double xmin = 1e30, xmax = -1e30, ymin = 1e30, ymax = -1e30;
  for (const cv::Point2d& p : undistort_normalised(ref, border)) {
    const Eigen::Vector3d r = to_rect * Eigen::Vector3d(p.x, p.y, 1);
    if (!(r.z() > 1e-6))
      throw core::Error(who + "the reference camera's view does not fit a rectified image");
    xmin = std::min(xmin, r.x() / r.z());
    xmax = std::max(xmax, r.x() / r.z());
    ymin = std::min(ymin, r.y() / r.z());
    ymax = std::max(ymax, r.y() / r.z());
  }
  // Checked before the conversion to int: extreme focal lengths make sizes no int holds.
  const double width = std::ceil(g.f * (xmax - xmin) - 1e-6) + 1;
  const double height = std::ceil(g.f * (ymax - ymin) - 1e-6) + 1;
  if (!(width <= 2.0 * ref.width && height <= 2.0 * ref.height)) {
    auto text = [](double v) { return std::to_string(std::llround(std::min(v, 1e15))); };
    throw core::Error(who + "rectification would more than double the image size (" + text(width) +
                      "x" + text(height) +
                      "): the lens distortion, the camera rotations or the focal lengths differ "
                      "too much");
  }
  g.width = int(width);
  g.height = int(height);
  g.cx = -g.f * xmin;
  g.cy = -g.f * ymin;
  return g;
}

RectificationMaps make_rectification_maps(const core::Cluster& cluster,
                                          const RectifiedGeometry& g) {
  RectificationMaps m;
  for (int j = 0; j < kTripletSize; ++j) {
    const core::Camera& cam = triplet_camera(cluster, j);
    const Eigen::Matrix3d to_cam = cam.extrinsics.rotation.transpose() * g.rotation;
    cv::Mat map(g.height, g.width, CV_32FC2);
    for (int v = 0; v < g.height; ++v) {
      auto* row = map.ptr<cv::Vec2f>(v);
      for (int u = 0; u < g.width; ++u) {
        const Eigen::Vector3d r = to_cam * Eigen::Vector3d((u - g.cx) / g.f, (v - g.cy) / g.f, 1);
        if (!(r.z() > 1e-6)) {
          row[u] = cv::Vec2f(-1e4f, -1e4f);
          continue;
        }
        const Eigen::Vector2d d = cam.distort_normalised({r.x() / r.z(), r.y() / r.z()});
        row[u] = cv::Vec2f(float(cam.intrinsics.fx * d.x() + cam.intrinsics.cx),
                           float(cam.intrinsics.fy * d.y() + cam.intrinsics.cy));
      }
    }
    cv::convertMaps(map, cv::noArray(), m.map1[j], m.map2[j], CV_16SC2);
    const cv::Mat inside(cam.height, cam.width, CV_8U, cv::Scalar(255));
    cv::remap(inside, m.valid[j], m.map1[j], m.map2[j], cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(0));
  }

  const core::Camera& ref = triplet_camera(cluster, 0);
  std::vector<cv::Point2d> pixels;
  pixels.reserve(std::size_t(ref.width) * ref.height);
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      pixels.emplace_back(x, y);
  const std::vector<cv::Point2d> normalised = undistort_normalised(ref, pixels);
  const Eigen::Matrix3d to_rect = g.rotation.transpose() * ref.extrinsics.rotation;
  m.reference_to_rectified.create(ref.height, ref.width, CV_32FC2);
  m.depth_factor.create(ref.height, ref.width, CV_32F);
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      const cv::Point2d& p = normalised[std::size_t(y) * ref.width + x];
      const Eigen::Vector3d r = to_rect * Eigen::Vector3d(p.x, p.y, 1);
      // A point at rectified depth Z on this ray is Z * r / r.z; its reference z is Z / r.z.
      m.reference_to_rectified.at<cv::Vec2f>(y, x) =
          cv::Vec2f(float(g.f * r.x() / r.z() + g.cx), float(g.f * r.y() / r.z() + g.cy));
      m.depth_factor.at<float>(y, x) = float(1.0 / r.z());
    }
  return m;
}

}  // namespace ti::stereo
