// Morton (Z-order) codes: points near in space get near codes, so sorting by them makes what is
// read one after another lie together in memory.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace ti::skeleton {

// Interleaves the low 21 bits of x, y and z: bit i of x goes to bit 3i, of y to 3i + 1, of z to
// 3i + 2.
inline std::uint64_t morton_code(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  auto spread = [](std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  return spread(x) | spread(y) << 1 | spread(z) << 2;
}

// The indices of `points` in the Morton order of their cells (edge cell_m, from the points'
// lowest corner); ties keep their order. Points that are not finite come last.
inline std::vector<std::uint32_t> morton_order(const std::vector<Eigen::Vector3f>& points,
                                               double cell_m) {
  Eigen::Vector3f low = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  for (const Eigen::Vector3f& p : points)
    if (p.allFinite())
      low = low.cwiseMin(p);
  const auto inv = float(1 / cell_m);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::uint64_t code = std::numeric_limits<std::uint64_t>::max();
    if (points[i].allFinite()) {
      const Eigen::Vector3f c = ((points[i] - low) * inv).cwiseMax(0.0f).cwiseMin(2097151.0f);
      code = morton_code(std::uint32_t(c.x()), std::uint32_t(c.y()), std::uint32_t(c.z()));
    }
    keyed.emplace_back(code, std::uint32_t(i));
  }
  std::stable_sort(keyed.begin(), keyed.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::uint32_t> order;
  order.reserve(keyed.size());
  for (const auto& [code, i] : keyed)
    order.push_back(i);
  return order;
}

}  // namespace ti::skeleton
