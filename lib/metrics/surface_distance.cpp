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

// Long as one piece: the triangle grid's two passes (count, fill) over the same bounds.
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
  // Bounding spheres and cell ranges of the triangles; the grid spans them all.
  std::vector<std::array<std::int64_t, 6>> ranges(triangles_.size());
  Eigen::Vector3d lo_all = Eigen::Vector3d::Constant(1e300), hi_all = -lo_all;
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const int i : triangles_[t]) {
      if (i < 0 || std::size_t(i) >= vertices_.size())
        throw core::Error("surface distance: triangle " + std::to_string(t) + " names vertex " +
                          std::to_string(i) + " of " + std::to_string(vertices_.size()));
      lo = lo.cwiseMin(vertices_[i]);
      hi = hi.cwiseMax(vertices_[i]);
    }
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    double radius = 0;
    for (const int i : triangles_[t])
      radius = std::max(radius, (vertices_[i] - centre).norm());
    spheres_.emplace_back(centre.x(), centre.y(), centre.z(), radius);
    lo_all = lo_all.cwiseMin(lo);
    hi_all = hi_all.cwiseMax(hi);
  }
  origin_ = lo_all;
  double cells_d = 1;
  for (int a = 0; a < 3; ++a)
    cells_d *= std::floor((hi_all[a] - lo_all[a]) / cell_m_) + 1;
  if (cells_d > double(1 << 28))
    throw core::Error("surface distance: the mesh spans too many cells (" +
                      std::to_string(cells_d) + "); use larger cells");
  std::int64_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    dims_[a] = std::int64_t(std::floor((hi_all[a] - lo_all[a]) / cell_m_)) + 1;
    cells *= dims_[a];
  }
  auto cell_of = [&](const Eigen::Vector3d& p, int a) {
    return std::clamp(std::int64_t(std::floor((p[a] - origin_[a]) / cell_m_)), std::int64_t(0),
                      dims_[a] - 1);
  };
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const int i : triangles_[t]) {
      lo = lo.cwiseMin(vertices_[i]);
      hi = hi.cwiseMax(vertices_[i]);
    }
    for (int a = 0; a < 3; ++a) {
      ranges[t][a] = cell_of(lo, a);
      ranges[t][3 + a] = cell_of(hi, a);
    }
  }
  // Two passes: count per cell, then fill (compressed sparse rows).
  start_.assign(std::size_t(cells) + 1, 0);
  auto for_cells = [&](const std::array<std::int64_t, 6>& r, auto&& f) {
    for (std::int64_t k = r[2]; k <= r[5]; ++k)
      for (std::int64_t j = r[1]; j <= r[4]; ++j)
        for (std::int64_t i = r[0]; i <= r[3]; ++i)
          f(std::size_t((k * dims_[1] + j) * dims_[0] + i));
  };
  std::uint64_t entries = 0;
  for (const auto& r : ranges)
    entries += std::uint64_t(r[3] - r[0] + 1) * std::uint64_t(r[4] - r[1] + 1) *
               std::uint64_t(r[5] - r[2] + 1);
  if (entries >= (std::uint64_t(1) << 31))
    throw core::Error("surface distance: the triangles cover too many cells (" +
                      std::to_string(entries) + " entries); use larger cells");
  for (const auto& r : ranges)
    for_cells(r, [&](std::size_t c) { ++start_[c + 1]; });
  for (std::size_t c = 0; c < std::size_t(cells); ++c)
    start_[c + 1] += start_[c];
  entries_.resize(start_.back());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t t = 0; t < ranges.size(); ++t)
    for_cells(ranges[t], [&](std::size_t c) { entries_[fill[c]++] = std::uint32_t(t); });
}

double SurfaceDistance::distance(const Eigen::Vector3f& pf, double cap_m) const {
  if (!(cap_m > 0) || !std::isfinite(cap_m))
    throw core::Error("surface distance: the cap must be a positive number of metres");
  const Eigen::Vector3d p = pf.cast<double>();
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e4)
    return cap_m;
  std::array<std::int64_t, 3> c{};
  for (int a = 0; a < 3; ++a)
    c[a] = std::int64_t(std::floor((p[a] - origin_[a]) / cell_m_));
  double best = cap_m;
  auto visit = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2])
      return;
    const std::size_t cell = std::size_t((k * dims_[1] + j) * dims_[0] + i);
    for (std::uint32_t e = start_[cell]; e < start_[cell + 1]; ++e) {
      const std::uint32_t t = entries_[e];
      const Eigen::Vector4d& sphere = spheres_[t];
      if ((p - sphere.head<3>()).norm() - sphere.w() >= best)
        continue;
      const auto& tri = triangles_[t];
      best = std::min(best, point_triangle_distance(p, vertices_[tri[0]], vertices_[tri[1]],
                                                    vertices_[tri[2]]));
    }
  };
  // The distance from p to the grid's box: cells nearer than that do not exist.
  double outside = 0;
  for (int a = 0; a < 3; ++a) {
    const double lo = origin_[a], hi = origin_[a] + double(dims_[a]) * cell_m_;
    const double d = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
    outside = std::max(outside, d);
  }
  if (outside >= cap_m)
    return cap_m;
  // Ring r holds the cells at Chebyshev distance r from p's cell; after it every triangle
  // nearer than r cells (r * cell_m) has been seen.
  const std::int64_t max_ring = std::int64_t(std::ceil(cap_m / cell_m_)) + 1;
  for (std::int64_t r = 0; r <= max_ring; ++r) {
    for (std::int64_t k = c[2] - r; k <= c[2] + r; ++k)
      for (std::int64_t j = c[1] - r; j <= c[1] + r; ++j) {
        if (std::abs(k - c[2]) == r || std::abs(j - c[1]) == r) {
          for (std::int64_t i = c[0] - r; i <= c[0] + r; ++i)
            visit(i, j, k);
        } else {
          visit(c[0] - r, j, k);
          if (r > 0)
            visit(c[0] + r, j, k);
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
