// Where a cloud has points: a dense bit grid over the cloud's bounding box, a cell set when a
// point lies in it or in one of its 26 neighbours. The tracker asks it, for every sampled model
// point of every link, whether the cloud has anything near (a link placed where nothing was seen
// is charged for it), so a query must be one bit test.
//
// Thread-safety: one grid per thread; queries are const.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::skeleton {

// The box of the finite points among `points` (NaN and infinities left out) into lo and hi;
// false, leaving them unspecified, when there is none.
bool finite_bounds(std::span<const Eigen::Vector3f> points, Eigen::Vector3f& lo,
                   Eigen::Vector3f& hi);

class OccupancyGrid {
 public:
  // Rebuilds the grid from `points` with cells of `cell_m`. A cloud whose box would need more
  // than `max_cells` cells gets coarser cells (so a stray far point cannot exhaust memory).
  void build(std::span<const Eigen::Vector3f> points, double cell_m,
             std::size_t max_cells = std::size_t(1) << 24);

  // Whether a point of the cloud lies within the cell of `p` or a neighbouring one (false outside
  // the grid, for NaN and for an empty cloud).
  bool near(const Eigen::Vector3f& p) const {
    const Eigen::Vector3f c = (p - origin_) * inv_cell_;
    if (!(c.x() >= 0 && c.y() >= 0 && c.z() >= 0))
      return false;
    const auto x = unsigned(c.x()), y = unsigned(c.y()), z = unsigned(c.z());
    if (x >= nx_ || y >= ny_ || z >= nz_)
      return false;
    const std::size_t i = (std::size_t(z) * ny_ + y) * nx_ + x;
    return (bits_[i >> 6] >> (i & 63)) & 1;
  }

  float cell_m() const { return inv_cell_ > 0 ? 1 / inv_cell_ : 0; }

 private:
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 0;
  unsigned nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint64_t> bits_;
};

}  // namespace ti::skeleton
