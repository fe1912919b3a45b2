#include "radii.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"

namespace ti::skeleton {
namespace {

// The posed axis of a link.
struct Axis {
  Eigen::Vector3d a, b, u;  // joint, tip, unit direction
  double length;
};

// Distance of p from the axis when p lies beside it (its projection between joint and tip), else
// a negative number.
double beside(const Eigen::Vector3d& p, const Axis& x) {
  const double t = (p - x.a).dot(x.u);
  if (!(t >= 0 && t <= x.length))
    return -1;
  return (p - x.a - t * x.u).norm();
}

double quantile_of(std::vector<double>& v, double q) {
  auto at = v.begin() + std::ptrdiff_t(q * double(v.size() - 1));
  std::nth_element(v.begin(), at, v.end());
  return *at;
}

}  // namespace

void check_radius_options(const RadiusOptions& options) {
  if (!(options.quantile >= 0 && options.quantile <= 1))
    throw core::Error("radius measurement: quantile " + std::to_string(options.quantile) +
                      " is not in [0, 1]");
  if (!(options.min_radius_m > 0) || !(options.max_radius_m >= options.min_radius_m) ||
      !std::isfinite(options.max_radius_m))
    throw core::Error(
        "radius measurement: the radius range [" + std::to_string(options.min_radius_m) + ", " +
        std::to_string(options.max_radius_m) + "] m must be positive, finite and not empty");
  if (options.refinements < 0)
    throw core::Error("radius measurement: " + std::to_string(options.refinements) +
                      " refinements; they must not be negative");
}

RadiusMeasurement measure_radii(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                                const std::vector<Eigen::Isometry3d>& transforms,
                                const RadiusOptions& options,
                                const SegmentationOptions& segmentation) {
  if (transforms.size() != skeleton.links.size())
    throw core::Error("radius measurement: " + std::to_string(transforms.size()) +
                      " link transforms for a skeleton of " +
                      std::to_string(skeleton.links.size()) + " links");
  check_radius_options(options);
  const int links = skeleton.size();
  std::vector<Axis> axes(static_cast<std::size_t>(links));
  for (int l = 0; l < links; ++l) {
    const core::Link& link = skeleton.links[l];
    const Eigen::Vector3d a = transforms[l] * link.joint_rest_m;
    const Eigen::Vector3d b = transforms[l] * link.tip_rest_m;
    const double length = (b - a).norm();
    axes[l] = {a, b, length > 0 ? Eigen::Vector3d((b - a) / length) : Eigen::Vector3d::UnitY(),
               length};
  }

  RadiusMeasurement out;
  out.skeleton = skeleton;
  out.points.assign(std::size_t(links), 0);
  out.measured.assign(std::size_t(links), false);
  std::vector<int> label(cloud.size(), -1);
  // Step 1: the nearest axis, radii aside.
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.position(i).cast<double>();
    if (!p.allFinite())
      continue;
    double best = options.max_radius_m;
    for (int l = 0; l < links; ++l) {
      const double d = segment_distance(p, axes[l].a, axes[l].b);
      if (d <= best) {
        best = d;
        label[i] = l;
      }
    }
  }
  std::vector<std::vector<double>> distances(static_cast<std::size_t>(links));
  // Step 2 from `label`; returns the largest relative change of a radius.
  auto measure = [&]() {
    for (std::vector<double>& d : distances)
      d.clear();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const int l = label[i];
      if (l < 0)
        continue;
      const double d = beside(cloud.position(i).cast<double>(), axes[l]);
      if (d >= 0)
        distances[l].push_back(d);
    }
    double change = 0;
    for (int l = 0; l < links; ++l) {
      out.points[l] = distances[l].size();
      out.measured[l] = distances[l].size() >= options.min_points && distances[l].size() > 0;
      double& r = out.skeleton.links[l].radius_m;
      if (!out.measured[l]) {
        r = skeleton.links[l].radius_m;  // too few points (now): the input's
        continue;
      }
      const double next = std::clamp(quantile_of(distances[l], options.quantile),
                                     options.min_radius_m, options.max_radius_m);
      change = std::max(change, std::abs(next - r) / std::max(r, 1e-9));
      r = next;
    }
    return change;
  };
  measure();
  for (int k = 0; k < options.refinements; ++k) {
    const Segmentation seg = segment_points(cloud, out.skeleton, transforms, segmentation);
    label = seg.link;
    ++out.refinements;
    if (!(measure() > 0.01))
      break;
  }
  return out;
}

}  // namespace ti::skeleton
