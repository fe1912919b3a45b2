#include "segmentation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"

namespace ti::skeleton {

double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * d)).norm();
}

double cylinder_outside(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, double radius) {
  const Eigen::Vector3d d = b - a;
  const double length = d.norm();
  if (!(length > 0))
    return (p - a).norm() - radius;
  const Eigen::Vector3d u = d / length;
  const double t = (p - a).dot(u);
  const double radial = (p - a - t * u).norm() - radius;  // > 0 outside the wall
  const double beyond = std::max(-t, t - length);         // > 0 beyond an end face
  if (beyond > 0)
    return radial > 0 ? std::sqrt(radial * radial + beyond * beyond) : beyond;
  return radial > 0 ? radial : std::max(radial, beyond);
}

Segmentation segment_points(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                            const std::vector<Eigen::Isometry3d>& transforms,
                            const SegmentationOptions& options) {
  if (transforms.size() != skeleton.links.size())
    throw core::Error("segmentation: " + std::to_string(transforms.size()) +
                      " link transforms for a skeleton of " +
                      std::to_string(skeleton.links.size()) + " links");
  const int links = skeleton.size();
  std::vector<Eigen::Vector3d> joint(links), tip(links);
  std::vector<double> radius(links), allowed(links);
  for (int l = 0; l < links; ++l) {
    const core::Link& link = skeleton.links[l];
    joint[l] = transforms[l] * link.joint_rest_m;
    tip[l] = transforms[l] * link.tip_rest_m;
    radius[l] = link.radius_m;
    allowed[l] = options.max_outside * link.radius_m + options.margin_m;
  }
  Segmentation s;
  const std::size_t n = cloud.size();
  s.link.assign(n, -1);
  s.nearest.assign(n, -1);
  s.outside_m.assign(n, std::numeric_limits<float>::infinity());
  s.counts.assign(std::size_t(links), 0);
  // Candidates per cell of a coarse grid over the cloud: cylinder_outside changes by at most
  // the distance moved (it is 1-Lipschitz), so a link whose distance at a cell's centre, less
  // the cell's half diagonal, exceeds another's plus the half diagonal is nearest to no point
  // of the cell. Each point then tries its cell's few candidates, in link order (the same
  // choice as trying them all).
  const core::BoundingBox box = cloud.bounds();
  const Eigen::Vector3d lo = box.min_m.cast<double>();
  const Eigen::Vector3d extent = (box.max_m - box.min_m).cast<double>();
  double cell = 0.08;
  while (extent.maxCoeff() / cell > 128)
    cell *= 2;
  const Eigen::Vector3i dims = (extent / cell).cast<int>() + Eigen::Vector3i::Ones();
  const double half_diagonal = cell * std::sqrt(3.0) / 2;
  std::vector<std::int32_t> first(std::size_t(dims.prod()), -1);  // into candidates, or -1
  std::vector<std::uint8_t> count(first.size(), 0);
  std::vector<std::int16_t> candidates;
  std::vector<double> centre_outside(static_cast<std::size_t>(links));
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = cloud.position(i).cast<double>();
    if (!p.allFinite()) {
      ++s.unexplained;
      continue;
    }
    const Eigen::Vector3i c =
        ((p - lo) / cell).cast<int>().cwiseMax(0).cwiseMin(dims - Eigen::Vector3i::Ones());
    const std::size_t k =
        (std::size_t(c.z()) * std::size_t(dims.y()) + std::size_t(c.y())) * std::size_t(dims.x()) +
        std::size_t(c.x());
    if (first[k] < 0) {
      const Eigen::Vector3d q = lo + (c.cast<double>() + Eigen::Vector3d::Constant(0.5)) * cell;
      double best_upper = std::numeric_limits<double>::infinity();
      for (int l = 0; l < links; ++l) {
        centre_outside[std::size_t(l)] = cylinder_outside(q, joint[l], tip[l], radius[l]);
        best_upper = std::min(best_upper, centre_outside[std::size_t(l)] + half_diagonal);
      }
      first[k] = std::int32_t(candidates.size());
      for (int l = 0; l < links; ++l)
        if (centre_outside[std::size_t(l)] - half_diagonal <= best_upper) {
          candidates.push_back(std::int16_t(l));
          ++count[k];
        }
    }
    int best = -1;
    double best_outside = std::numeric_limits<double>::infinity();
    for (int m = 0; m < count[k]; ++m) {
      const int l = candidates[std::size_t(first[k] + m)];
      const double outside = cylinder_outside(p, joint[l], tip[l], radius[l]);
      if (outside < best_outside) {
        best_outside = outside;
        best = l;
      }
    }
    s.nearest[i] = best;
    s.outside_m[i] = float(best_outside);
    if (best >= 0 && best_outside <= allowed[best]) {
      s.link[i] = best;
      ++s.counts[std::size_t(best)];
    } else {
      ++s.unexplained;
    }
  }
  return s;
}

std::vector<LinkModel> link_models(const core::PointCloud& cloud, const Segmentation& segmentation,
                                   const std::vector<Eigen::Isometry3d>& transforms) {
  if (segmentation.link.size() != cloud.size())
    throw core::Error("link models: a segmentation of " + std::to_string(segmentation.link.size()) +
                      " points for a cloud of " + std::to_string(cloud.size()));
  std::vector<LinkModel> models(transforms.size());
  for (std::size_t l = 0; l < models.size() && l < segmentation.counts.size(); ++l) {
    models[l].rest_points.reserve(segmentation.counts[l]);
    models[l].colours.reserve(segmentation.counts[l]);
  }
  std::vector<Eigen::Isometry3d> inverse(transforms.size());
  for (std::size_t l = 0; l < transforms.size(); ++l)
    inverse[l] = transforms[l].inverse();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int l = segmentation.link[i];
    if (l < 0)
      continue;
    if (std::size_t(l) >= transforms.size())
      throw core::Error("link models: point " + std::to_string(i) + " names link " +
                        std::to_string(l) + " of " + std::to_string(transforms.size()));
    models[l].rest_points.push_back((inverse[l] * cloud.position(i).cast<double>()).cast<float>());
    models[l].colours.push_back(cloud.colour(i));
  }
  return models;
}

}  // namespace ti::skeleton
