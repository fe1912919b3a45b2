#include "occupancy_grid.h"

#include <algorithm>
#include <cmath>

namespace ti::skeleton {

bool finite_bounds(std::span<const Eigen::Vector3f> points, Eigen::Vector3f& lo,
                   Eigen::Vector3f& hi) {
  lo = Eigen::Vector3f::Constant(INFINITY);
  hi = -lo;
  for (const Eigen::Vector3f& p : points)
    if (p.allFinite()) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  return lo.x() <= hi.x();
}

void OccupancyGrid::build(std::span<const Eigen::Vector3f> points, double cell_m,
                          std::size_t max_cells) {
  nx_ = ny_ = nz_ = 0;
  bits_.clear();
  Eigen::Vector3f lo, hi;
  if (!finite_bounds(points, lo, hi) || !(cell_m > 0))
    return;
  // One cell of margin on every side, for the neighbours of the outermost points.
  double cell = cell_m;
  Eigen::Vector3d extent = (hi - lo).cast<double>();
  auto cells = [&](double c) {
    return (std::floor(extent.x() / c) + 3) * (std::floor(extent.y() / c) + 3) *
           (std::floor(extent.z() / c) + 3);
  };
  while (cells(cell) > double(max_cells))
    cell *= 2;
  inv_cell_ = float(1 / cell);
  origin_ = lo - Eigen::Vector3f::Constant(float(cell));
  nx_ = unsigned(std::floor(extent.x() / cell)) + 3;
  ny_ = unsigned(std::floor(extent.y() / cell)) + 3;
  nz_ = unsigned(std::floor(extent.z() / cell)) + 3;
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  bits_.assign((n + 63) / 64, 0);
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite())
      continue;
    const Eigen::Vector3f c = (p - origin_) * inv_cell_;
    const unsigned x = std::min(unsigned(c.x()), nx_ - 2), y = std::min(unsigned(c.y()), ny_ - 2),
                   z = std::min(unsigned(c.z()), nz_ - 2);
    for (unsigned dz = z - 1; dz <= z + 1; ++dz)
      for (unsigned dy = y - 1; dy <= y + 1; ++dy)
        for (unsigned dx = x - 1; dx <= x + 1; ++dx) {
          const std::size_t i = (std::size_t(dz) * ny_ + dy) * nx_ + dx;
          bits_[i >> 6] |= std::uint64_t(1) << (i & 63);
        }
  }
}

}  // namespace ti::skeleton
