#include "rig_comparison.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace ti::calibration {

namespace {

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / std::numbers::pi;
}

double median(std::vector<double> v) {
  if (v.empty())
    return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

RigDifference compare_rigs(const core::Rig& a, const core::Rig& b) {
  std::vector<std::pair<const core::Camera*, const core::Camera*>> pairs;
  RigDifference out;
  for (const core::Cluster& ca : a.clusters) {
    const core::Cluster* cb = b.find(ca.id);
    if (!cb)
      continue;
    for (core::CameraRole role : core::kCameraRoles) {
      pairs.emplace_back(&ca.camera(role), &cb->camera(role));
      CameraDifference d;
      d.cluster = ca.id;
      d.role = role;
      out.cameras.push_back(d);
    }
  }
  if (pairs.size() < 3)
    throw core::Error("rig comparison: the rigs share fewer than three cameras");
  Eigen::Matrix3Xd pa(3, long(pairs.size())), pb(3, long(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    pa.col(long(i)) = pairs[i].first->extrinsics.translation_m;
    pb.col(long(i)) = pairs[i].second->extrinsics.translation_m;
  }
  out.alignment.matrix() = Eigen::umeyama(pa, pb, false);
  std::vector<double> centres, angles;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const core::Camera &x = *pairs[i].first, &y = *pairs[i].second;
    CameraDifference& d = out.cameras[i];
    d.centre_mm = 1000 * (x.extrinsics.translation_m - y.extrinsics.translation_m).norm();
    d.angle_deg = angle_deg(x.extrinsics.rotation, y.extrinsics.rotation);
    d.aligned_centre_mm =
        1000 * (out.alignment * x.extrinsics.translation_m - y.extrinsics.translation_m).norm();
    d.aligned_angle_deg =
        angle_deg(out.alignment.linear() * x.extrinsics.rotation, y.extrinsics.rotation);
    d.focal_percent = 100 * std::max(std::abs(x.intrinsics.fx - y.intrinsics.fx) / y.intrinsics.fx,
                                     std::abs(x.intrinsics.fy - y.intrinsics.fy) / y.intrinsics.fy);
    d.principal_px =
        std::hypot(x.intrinsics.cx - y.intrinsics.cx, x.intrinsics.cy - y.intrinsics.cy);
    out.max_centre_mm = std::max(out.max_centre_mm, d.centre_mm);
    out.max_angle_deg = std::max(out.max_angle_deg, d.angle_deg);
    out.max_aligned_centre_mm = std::max(out.max_aligned_centre_mm, d.aligned_centre_mm);
    out.max_aligned_angle_deg = std::max(out.max_aligned_angle_deg, d.aligned_angle_deg);
    out.max_focal_percent = std::max(out.max_focal_percent, d.focal_percent);
    out.max_principal_px = std::max(out.max_principal_px, d.principal_px);
    centres.push_back(d.aligned_centre_mm);
    angles.push_back(d.aligned_angle_deg);
  }
  out.median_aligned_centre_mm = median(centres);
  out.median_aligned_angle_deg = median(angles);
  return out;
}

}  // namespace ti::calibration
