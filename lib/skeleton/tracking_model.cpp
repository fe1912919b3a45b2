#include "tracking_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "core/error.h"
#include "voxel_subsample.h"

namespace ti::skeleton {
namespace {

std::span<const float> as_floats(const std::vector<Eigen::Vector3f>& v) {
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
  return {reinterpret_cast<const float*>(v.data()), 3 * v.size()};
}

// Points bucketed on a dense grid of cell `cell_m` for radius searches (cell = radius).
class RadiusGrid {
 public:
  RadiusGrid(const std::vector<Eigen::Vector3f>& points, float cell_m) : points_(points) {
    lo_ = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector3f hi = -lo_;
    for (const Eigen::Vector3f& p : points) {
      lo_ = lo_.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    inv_ = 1 / cell_m;
    for (int a = 0; a < 3; ++a)
      n_[a] = std::max(1, int(std::floor((hi[a] - lo_[a]) * inv_)) + 1);
    start_.assign(std::size_t(n_[0]) * n_[1] * n_[2] + 1, 0);
    std::vector<std::size_t> cell(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      cell[i] = index(coords(points[i]));
      ++start_[cell[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c)
      start_[c] += start_[c - 1];
    order_.resize(points.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i)
      order_[fill[cell[i]]++] = std::uint32_t(i);
  }

  // Calls f(point) for every point within `radius` (<= the cell) of q.
  template <typename F>
  void for_each_near(const Eigen::Vector3f& q, float radius, F&& f) const {
    for_each_index_near(q, radius, [&](std::uint32_t i) { f(points_[i]); });
  }
  // Calls f(index) for every point within `radius` (<= the cell) of q.
  template <typename F>
  void for_each_index_near(const Eigen::Vector3f& q, float radius, F&& f) const {
    const Eigen::Vector3i c = coords(q);
    for (int z = std::max(0, c.z() - 1); z <= std::min(n_[2] - 1, c.z() + 1); ++z)
      for (int y = std::max(0, c.y() - 1); y <= std::min(n_[1] - 1, c.y() + 1); ++y)
        for (int x = std::max(0, c.x() - 1); x <= std::min(n_[0] - 1, c.x() + 1); ++x) {
          const std::size_t cell = index({x, y, z});
          for (std::size_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            const Eigen::Vector3f& p = points_[order_[k]];
            if ((p - q).squaredNorm() <= radius * radius)
              f(order_[k]);
          }
        }
  }

 private:
  Eigen::Vector3i coords(const Eigen::Vector3f& p) const {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(int(std::floor((p[a] - lo_[a]) * inv_)), 0, n_[a] - 1);
    return c;
  }
  std::size_t index(const Eigen::Vector3i& c) const {
    return (std::size_t(c.z()) * std::size_t(n_[1]) + std::size_t(c.y())) * std::size_t(n_[0]) +
           std::size_t(c.x());
  }

  const std::vector<Eigen::Vector3f>& points_;
  Eigen::Vector3f lo_;
  float inv_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<std::size_t> start_;
  std::vector<std::uint32_t> order_;
};

// Unit direction from the nearest point of the segment a-b to p (any unit vector when p is on it).
Eigen::Vector3f away_from_axis(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                               const Eigen::Vector3f& b) {
  const Eigen::Vector3f d = b - a;
  const float t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-12f), 0.0f, 1.0f);
  const Eigen::Vector3f r = p - (a + t * d);
  const float n = r.norm();
  return n > 1e-9f ? Eigen::Vector3f(r / n) : Eigen::Vector3f(d.normalized());
}

// The closest-point maps and the coarse sample of a surface whose points and normals are set.
void make_maps(LinkSurface& s, const ModelOptions& options) {
  s.map = ClosestPointMap(s.points, options.cell_m, options.reach_m);
  // The coarse map: the first model point of every coarse voxel.
  VoxelSubsampler subsample;
  subsample.run(as_floats(s.points), options.coarse_voxel_m);
  std::vector<std::uint32_t> subset;
  std::vector<bool> taken(subsample.points().size(), false);
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const std::uint32_t v = subsample.voxel_of_point()[i];
    if (v != VoxelSubsampler::kNone && !taken[v]) {
      taken[v] = true;
      subset.push_back(std::uint32_t(i));
    }
  }
  s.coarse = ClosestPointMap(s.points, subset, options.coarse_cell_m, options.coarse_reach_m);
  s.sample = std::move(subset);
}

}  // namespace

bool refine_link_surface(LinkSurface& surface, std::span<const Eigen::Vector3f> points,
                         std::span<const float> weights, const ModelOptions& options,
                         double radius_m, double min_weight) {
  if (points.size() != weights.size() || !(radius_m > 0))
    throw core::Error("tracking model: refine needs one weight per point and a positive radius");
  if (points.empty() || surface.points.empty())
    return false;
  const std::vector<Eigen::Vector3f> in(points.begin(), points.end());
  // A tube along the normal, not a ball: a ball smaller than the scatter would see only the
  // side of it the model point is on, and move it there.
  const auto radius = float(radius_m), reach = 2 * float(radius_m);
  const RadiusGrid grid(in, reach);
  bool moved = false;
  for (std::size_t k = 0; k < surface.points.size(); ++k) {
    Eigen::Vector3f& m = surface.points[k];
    const Eigen::Vector3f& n = surface.normals[k];
    double w = 0, offset = 0;
    grid.for_each_index_near(m, reach, [&](std::uint32_t j) {
      const Eigen::Vector3f d = in[j] - m;
      const float along = n.dot(d);
      if (d.squaredNorm() - along * along > radius * radius)
        return;
      w += weights[j];
      offset += double(weights[j]) * double(along);
    });
    if (w < min_weight)
      continue;  // too little seen near it: it stays
    m += float(offset / w) * n;
    moved = true;
  }
  if (moved)
    make_maps(surface, options);
  return moved;
}

TrackingModel build_tracking_model(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                                   const std::vector<Eigen::Isometry3d>& transforms,
                                   const ModelOptions& options) {
  if (!(options.voxel_m > 0) || !(options.normal_radius_m > 0) || !(options.coarse_voxel_m > 0) ||
      !(options.coarse_reach_m >= options.reach_m))
    throw core::Error(
        "tracking model: the model voxels and normal radius must be positive and the coarse "
        "reach at least the fine one");
  const Segmentation seg = segment_points(cloud, skeleton, transforms, options.segmentation);
  const std::vector<LinkModel> rest = link_models(cloud, seg, transforms);
  TrackingModel model;
  model.links.resize(rest.size());
  model.unexplained = seg.unexplained;
  model.segmented = cloud.size() - seg.unexplained;
  VoxelSubsampler subsample;
  for (std::size_t l = 0; l < rest.size(); ++l) {
    const std::vector<Eigen::Vector3f>& full = rest[l].rest_points;
    if (full.size() < options.min_points)
      continue;
    subsample.run(as_floats(full), options.voxel_m);
    if (subsample.points().size() < options.min_points)
      continue;
    LinkSurface& s = model.links[l];
    s.points = subsample.points();
    s.normals.resize(s.points.size());
    const core::Link& link = skeleton.links[l];
    const Eigen::Vector3f a = link.joint_rest_m.cast<float>(), b = link.tip_rest_m.cast<float>();
    const float radius = float(options.normal_radius_m);
    const RadiusGrid grid(full, radius);
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector3f& p = s.points[i];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
      int count = 0;
      grid.for_each_near(p, radius, [&](const Eigen::Vector3f& q) {
        const Eigen::Vector3d d = (q - p).cast<double>();
        sum += d;
        outer += d * d.transpose();
        ++count;
      });
      const Eigen::Vector3f out = away_from_axis(p, a, b);
      Eigen::Vector3f n = out;
      if (count >= 5) {
        const Eigen::Vector3d mean = sum / count;
        const Eigen::Matrix3d cov = outer / count - mean * mean.transpose();
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
        n = eig.eigenvectors().col(0).cast<float>().normalized();
        if (!n.allFinite())
          n = out;
      }
      s.normals[i] = n.dot(out) < 0 ? Eigen::Vector3f(-n) : n;
    }
    make_maps(s, options);
    model.points += s.points.size();
  }
  if (model.points == 0)
    throw core::Error("tracking model: no link has " + std::to_string(options.min_points) +
                      " points near it in the first frame (" + std::to_string(cloud.size()) +
                      " points; is the initial pose right?)");
  return model;
}

}  // namespace ti::skeleton
