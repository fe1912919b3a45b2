#include "point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ti::skeleton {

void PointGrid::build(std::span<const Eigen::Vector3f> points, float cell_m,
                      std::size_t max_cells) {
  points_ = points;
  if (points.empty())
    return;
  lo_ = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo_;
  for (const Eigen::Vector3f& p : points) {
    lo_ = lo_.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  cell_ = cell_m;
  const Eigen::Vector3f extent = hi - lo_;
  while (double(extent.x() / cell_ + 1) * double(extent.y() / cell_ + 1) *
             double(extent.z() / cell_ + 1) >
         double(max_cells))
    cell_ *= 2;
  inv_ = 1 / cell_;
  for (int a = 0; a < 3; ++a)
    n_[a] = int(extent[a] * inv_) + 1;
  const std::size_t cells = std::size_t(n_[0]) * std::size_t(n_[1]) * std::size_t(n_[2]);
  start_.assign(cells + 1, 0);
  std::vector<std::uint32_t> cell(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f c = (points[i] - lo_) * inv_;
    cell[i] = std::uint32_t((std::size_t(std::min(int(c.z()), n_[2] - 1)) * std::size_t(n_[1]) +
                             std::size_t(std::min(int(c.y()), n_[1] - 1))) *
                                std::size_t(n_[0]) +
                            std::size_t(std::min(int(c.x()), n_[0] - 1)));
    ++start_[cell[i] + 1];
  }
  for (std::size_t c = 1; c < start_.size(); ++c)
    start_[c] += start_[c - 1];
  order_.resize(points.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    order_[fill[cell[i]]++] = std::uint32_t(i);
}

int PointGrid::nearest(const Eigen::Vector3f& q, float max_m) const {
  if (points_.empty() || !q.allFinite())
    return -1;
  const Eigen::Vector3f c = (q - lo_) * inv_;
  const int cx = int(std::floor(c.x())), cy = int(std::floor(c.y())), cz = int(std::floor(c.z()));
  float best = max_m * max_m;
  int found = -1;
  const int rings = int(std::ceil(max_m * inv_)) + 1;
  for (int r = 0; r <= rings; ++r) {
    // Every point in ring r is at least (r - 1) cells away.
    const float inner = float(r - 1) * cell_;
    if (r > 1 && inner * inner > best)
      break;
    for (int z = cz - r; z <= cz + r; ++z) {
      if (z < 0 || z >= n_[2])
        continue;
      for (int y = cy - r; y <= cy + r; ++y) {
        if (y < 0 || y >= n_[1])
          continue;
        const bool face = z == cz - r || z == cz + r || y == cy - r || y == cy + r;
        for (int x = cx - r; x <= cx + r; x += (face || r == 0) ? 1 : 2 * r) {
          if (x < 0 || x >= n_[0])
            continue;
          const std::size_t cell =
              (std::size_t(z) * std::size_t(n_[1]) + std::size_t(y)) * std::size_t(n_[0]) +
              std::size_t(x);
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            const float d = (points_[order_[k]] - q).squaredNorm();
            if (d < best) {
              best = d;
              found = int(order_[k]);
            }
          }
        }
      }
    }
  }
  return found;
}

}  // namespace ti::skeleton
