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
  const PosedCylinders cyl(skeleton, transforms);
  std::vector<double> allowed(static_cast<std::size_t>(links));
  for (int l = 0; l < links; ++l)
    allowed[std::size_t(l)] =
        options.max_outside * skeleton.links[std::size_t(l)].radius_m + options.margin_m;
  Segmentation s;
  const std::size_t n = cloud.size();
  s.link.assign(n, -1);
  s.outside_m.assign(n, std::numeric_limits<float>::infinity());
  s.counts.assign(std::size_t(links), 0);
  LinkCandidates grid(cyl, cloud.bounds());
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f pf = cloud.position(i);
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite()) {
      ++s.unexplained;
      continue;
    }
    int best = -1;
    double best_outside = std::numeric_limits<double>::infinity();
    for (const std::int16_t l : grid.candidates(pf)) {
      const double outside = cylinder_outside(p, cyl.joint[std::size_t(l)], cyl.tip[std::size_t(l)],
                                              cyl.radius[std::size_t(l)]);
      if (outside < best_outside) {
        best_outside = outside;
        best = l;
      }
    }
    if (best >= 0 && best_outside <= allowed[best]) {
      s.link[i] = best;
      s.outside_m[i] = float(best_outside);
      ++s.counts[std::size_t(best)];
    } else {
      ++s.unexplained;
    }
  }
  return s;
}

PosedCylinders::PosedCylinders(const core::Skeleton& skeleton,
                               const std::vector<Eigen::Isometry3d>& transforms) {
  if (transforms.size() != skeleton.links.size())
    throw core::Error("segmentation: " + std::to_string(transforms.size()) +
                      " link transforms for a skeleton of " +
                      std::to_string(skeleton.links.size()) + " links");
  for (std::size_t l = 0; l < skeleton.links.size(); ++l) {
    joint.push_back(transforms[l] * skeleton.links[l].joint_rest_m);
    tip.push_back(transforms[l] * skeleton.links[l].tip_rest_m);
    radius.push_back(skeleton.links[l].radius_m);
  }
}

LinkCandidates::LinkCandidates(const PosedCylinders& cylinders, const core::BoundingBox& box,
                               double cell_m)
    : cylinders_(cylinders), lo_(box.min_m.cast<double>()), cell_(cell_m) {
  const Eigen::Vector3d extent = box.max_m.cast<double>() - lo_;  // finite even for huge boxes
  while (extent.maxCoeff() / cell_ > 128)
    cell_ *= 2;
  dims_ = (extent / cell_).cast<int>() + Eigen::Vector3i::Ones();
  lo_f_ = box.min_m;
  top_ = (dims_ - Eigen::Vector3i::Ones()).cast<float>();
  inv_cell_ = float(1 / cell_);
  // A point's cell is found in float, so the point may lie this far outside it.
  margin_ = 1e-6 * (1 + extent.maxCoeff());
  first_.assign(std::size_t(dims_.prod()), -1);
  count_.assign(first_.size(), 0);
  centre_.resize(std::size_t(cylinders.size()));
}

void LinkCandidates::fill(std::size_t k) {
  const std::size_t nx = std::size_t(dims_.x()), ny = std::size_t(dims_.y());
  const Eigen::Vector3i c(int(k % nx), int(k / nx % ny), int(k / (nx * ny)));
  const double half_diagonal = cell_ * std::sqrt(3.0) / 2 + margin_;
  const Eigen::Vector3d q = lo_ + (c.cast<double>() + Eigen::Vector3d::Constant(0.5)) * cell_;
  double best_upper = std::numeric_limits<double>::infinity();
  for (int l = 0; l < cylinders_.size(); ++l) {
    centre_[std::size_t(l)] =
        cylinder_outside(q, cylinders_.joint[std::size_t(l)], cylinders_.tip[std::size_t(l)],
                         cylinders_.radius[std::size_t(l)]);
    best_upper = std::min(best_upper, centre_[std::size_t(l)] + half_diagonal);
  }
  first_[k] = std::int32_t(list_.size());
  for (int l = 0; l < cylinders_.size(); ++l)
    if (centre_[std::size_t(l)] - half_diagonal <= best_upper) {
      list_.push_back(std::int16_t(l));
      ++count_[k];
    }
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
