#include "closest_point_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"

namespace ti::skeleton {

ClosestPointMap::ClosestPointMap(std::span<const Eigen::Vector3f> points,
                                 std::span<const std::uint32_t> subset, double cell_m,
                                 double reach_m, std::size_t max_cells) {
  if (!(cell_m > 0) || !(reach_m > 0))
    throw core::Error("closest-point map: cell " + std::to_string(cell_m) + " m and reach " +
                      std::to_string(reach_m) + " m must be positive");
  if (points.size() > kMaxPoints)
    throw core::Error("closest-point map: " + std::to_string(points.size()) + " points; at most " +
                      std::to_string(kMaxPoints) + " (use a larger model voxel)");
  std::vector<std::uint32_t> all;
  if (subset.empty()) {
    all.resize(points.size());
    for (std::size_t i = 0; i < all.size(); ++i)
      all[i] = std::uint32_t(i);
    subset = all;
  }
  for (const std::uint32_t i : subset)
    if (i >= points.size())
      throw core::Error("closest-point map: subset index " + std::to_string(i) + " beyond " +
                        std::to_string(points.size()) + " points");
  if (points.empty())
    return;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const std::uint32_t i : subset) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite())
      throw core::Error("closest-point map: a point is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float cell = float(cell_m), reach = float(reach_m);
  origin_ = lo - Eigen::Vector3f::Constant(reach);
  const Eigen::Vector3f extent = hi - lo + Eigen::Vector3f::Constant(2 * reach);
  const double n[3] = {std::ceil(extent.x() / cell), std::ceil(extent.y() / cell),
                       std::ceil(extent.z() / cell)};
  if (n[0] * n[1] * n[2] > double(max_cells))
    throw core::Error("closest-point map: " + std::to_string(n[0] * n[1] * n[2]) +
                      " cells exceed the limit of " + std::to_string(max_cells));
  nx_ = std::max(1u, unsigned(n[0]));
  ny_ = std::max(1u, unsigned(n[1]));
  nz_ = std::max(1u, unsigned(n[2]));
  inv_cell_ = 1 / cell;
  centre_ = origin_ + 0.5f * cell * Eigen::Vector3f(float(nx_), float(ny_), float(nz_));
  radius_ = 0.5f * cell * Eigen::Vector3f(float(nx_), float(ny_), float(nz_)).norm();

  bx_ = (nx_ + 3) / 4;
  by_ = (ny_ + 3) / 4;

  // Every point claims the cells whose centres lie within reach, keeping the nearest claim.
  cells_.assign(std::size_t(bx_) * by_ * ((nz_ + 3) / 4) * 64, kNone);
  std::vector<float> best(cells_.size(), reach * reach);
  const int r = int(std::ceil(reach / cell));
  for (const std::uint32_t i : subset) {
    const Eigen::Vector3f c = (points[i] - origin_) * inv_cell_;
    const int cx = int(c.x()), cy = int(c.y()), cz = int(c.z());
    for (int z = std::max(0, cz - r); z <= std::min(int(nz_) - 1, cz + r); ++z) {
      const float dz = (float(z) + 0.5f) * cell + origin_.z() - points[i].z();
      for (int y = std::max(0, cy - r); y <= std::min(int(ny_) - 1, cy + r); ++y) {
        const float dy = (float(y) + 0.5f) * cell + origin_.y() - points[i].y();
        const float dyz = dy * dy + dz * dz;
        if (dyz > reach * reach)
          continue;
        for (int x = std::max(0, cx - r); x <= std::min(int(nx_) - 1, cx + r); ++x) {
          const float dx = (float(x) + 0.5f) * cell + origin_.x() - points[i].x();
          const float d = dx * dx + dyz;
          const std::size_t k = index(unsigned(x), unsigned(y), unsigned(z));
          if (d < best[k]) {
            best[k] = d;
            cells_[k] = std::uint16_t(i);
          }
        }
      }
    }
  }
}

}  // namespace ti::skeleton
