#include "surface_distance.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::metrics {

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Closest point by Voronoi regions of the triangle (vertices, edges, face).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0)
    return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3)
    return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    const double v = den > 0 ? d1 / den : 0;
    return (p - (a + v * ab)).norm();
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6)
    return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    const double w = den > 0 ? d2 / den : 0;
    return (p - (a + w * ac)).norm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    const double w = den > 0 ? (d4 - d3) / den : 0;
    return (p - (b + w * (c - b))).norm();
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {
    // Degenerate (collinear) triangle: the nearest of its edges.
    auto segment = [&](const Eigen::Vector3d& s, const Eigen::Vector3d& e) {
      const Eigen::Vector3d d = e - s;
      const double l2 = d.squaredNorm();
      const double t = l2 > 0 ? std::clamp((p - s).dot(d) / l2, 0.0, 1.0) : 0.0;
      return (p - (s + t * d)).norm();
    };
    return std::min({segment(a, b), segment(b, c), segment(c, a)});
  }
  const double v = vb / sum, w = vc / sum;
  return (p - (a + v * ab + w * ac)).norm();
}

std::int64_t SurfaceDistance::key(std::int64_t i, std::int64_t j, std::int64_t k) const {
  constexpr std::int64_t kBias = 1 << 20;
  return ((i + kBias) << 42) | ((j + kBias) << 21) | (k + kBias);
}

SurfaceDistance::SurfaceDistance(std::span<const Eigen::Vector3f> vertices,
                                 std::span<const std::array<int, 3>> triangles, double cell_m)
    : triangles_(triangles.begin(), triangles.end()), cell_m_(cell_m) {
  if (!(cell_m > 0) || !std::isfinite(cell_m))
    throw core::Error("surface distance: the cell size must be positive");
  if (triangles.empty())
    throw core::Error("surface distance: the mesh has no triangles");
  vertices_.reserve(vertices.size());
  for (const auto& v : vertices) {
    if (!v.allFinite() || v.cwiseAbs().maxCoeff() > 1e4)
      throw core::Error("surface distance: a vertex is not finite or farther than 10 km");
    vertices_.push_back(v.cast<double>());
  }
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const int i : triangles_[t]) {
      if (i < 0 || std::size_t(i) >= vertices_.size())
        throw core::Error("surface distance: triangle " + std::to_string(t) + " names vertex " +
                          std::to_string(i) + " of " + std::to_string(vertices_.size()));
      lo = lo.cwiseMin(vertices_[i]);
      hi = hi.cwiseMax(vertices_[i]);
    }
    const Eigen::Vector3d a = (lo / cell_m_).array().floor(), b = (hi / cell_m_).array().floor();
    for (std::int64_t i = std::int64_t(a.x()); i <= std::int64_t(b.x()); ++i)
      for (std::int64_t j = std::int64_t(a.y()); j <= std::int64_t(b.y()); ++j)
        for (std::int64_t k = std::int64_t(a.z()); k <= std::int64_t(b.z()); ++k)
          cells_[key(i, j, k)].push_back(std::uint32_t(t));
  }
}

double SurfaceDistance::distance(const Eigen::Vector3f& pf, double cap_m) const {
  const Eigen::Vector3d p = pf.cast<double>();
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e4)
    return cap_m;
  const Eigen::Vector3d c = (p / cell_m_).array().floor();
  const std::int64_t ci = std::int64_t(c.x()), cj = std::int64_t(c.y()), ck = std::int64_t(c.z());
  double best = cap_m;
  // Ring r covers the cells at Chebyshev distance r from p's cell; after it every triangle
  // nearer than r cells (r * cell_m) has been seen.
  const std::int64_t max_ring = std::int64_t(std::ceil(cap_m / cell_m_)) + 1;
  for (std::int64_t r = 0; r <= max_ring; ++r) {
    for (std::int64_t i = ci - r; i <= ci + r; ++i)
      for (std::int64_t j = cj - r; j <= cj + r; ++j)
        for (std::int64_t k = ck - r; k <= ck + r; ++k) {
          if (std::max({std::abs(i - ci), std::abs(j - cj), std::abs(k - ck)}) != r)
            continue;
          const auto it = cells_.find(key(i, j, k));
          if (it == cells_.end())
            continue;
          for (const std::uint32_t t : it->second) {
            const auto& tri = triangles_[t];
            best = std::min(best, point_triangle_distance(p, vertices_[tri[0]], vertices_[tri[1]],
                                                          vertices_[tri[2]]));
          }
        }
    if (best <= double(r) * cell_m_)
      break;
  }
  return std::min(best, cap_m);
}

DistanceSummary summarise_distances(std::vector<double> d) {
  DistanceSummary s;
  s.count = d.size();
  if (d.empty())
    return s;
  std::sort(d.begin(), d.end());
  double sum = 0;
  for (const double x : d) {
    sum += x;
    s.above_1cm += x > 0.01;
  }
  s.mean_m = sum / double(d.size());
  auto quantile = [&](double q) {
    const std::size_t i = std::min(d.size() - 1, std::size_t(q * double(d.size() - 1) + 0.5));
    return d[i];
  };
  s.median_m = quantile(0.5);
  s.p95_m = quantile(0.95);
  s.max_m = d.back();
  return s;
}

}  // namespace ti::metrics
