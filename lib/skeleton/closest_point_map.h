// The nearest model point to any query point in constant time: a dense grid over a small, fixed
// point set (one link's model in its rest frame), each cell holding the index of the model point
// nearest to the cell's centre. The tracker looks up every observed point in every link it might
// belong to on every iteration, so the search must cost one memory access, not a k-d tree walk.
//
// The map covers the points' bounding box enlarged by `reach_m`; cells farther than `reach_m` from
// every point hold -1. The point found is exact for the cell's centre, so for a query anywhere in
// the cell it is within half a cell diagonal of the true nearest distance.
//
// Thread-safety: immutable after construction; queries are const and reentrant.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::skeleton {

class ClosestPointMap {
 public:
  static constexpr std::size_t kMaxPoints = 65535;

  ClosestPointMap() = default;
  // Throws core::Error when the cell or reach is not positive, the map would exceed `max_cells`
  // (the point set is too large for the cell size), or there are more than kMaxPoints points.
  // Cells hold 16-bit indices: half the memory, so the maps of a whole skeleton stay in cache.
  ClosestPointMap(std::span<const Eigen::Vector3f> points, double cell_m, double reach_m,
                  std::size_t max_cells = std::size_t(1) << 26)
      : ClosestPointMap(points, {}, cell_m, reach_m, max_cells) {}
  // Only the points listed in `subset` take part (indices still refer to `points`); an empty
  // subset means all.
  ClosestPointMap(std::span<const Eigen::Vector3f> points, std::span<const std::uint32_t> subset,
                  double cell_m, double reach_m, std::size_t max_cells = std::size_t(1) << 26);

  // Index of the point nearest to the centre of q's cell; -1 outside the map or beyond reach.
  int nearest(const Eigen::Vector3f& q) const {
    const Eigen::Vector3f c = (q - origin_) * inv_cell_;
    if (!(c.x() >= 0 && c.y() >= 0 && c.z() >= 0))  // also rejects NaN
      return -1;
    const auto x = unsigned(c.x()), y = unsigned(c.y()), z = unsigned(c.z());
    if (x >= nx_ || y >= ny_ || z >= nz_)
      return -1;
    const std::uint16_t i = cells_[index(x, y, z)];
    return i == kNone ? -1 : int(i);
  }

  bool empty() const { return cells_.empty(); }
  std::size_t cell_count() const { return cells_.size(); }  // bricks padded to whole ones
  // Centre and radius of a sphere that holds the whole map (for a cheap rejection test).
  const Eigen::Vector3f& centre() const { return centre_; }
  float radius() const { return radius_; }

 private:
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  Eigen::Vector3f centre_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 1, radius_ = 0;
  unsigned nx_ = 0, ny_ = 0, nz_ = 0;
  unsigned bx_ = 0, by_ = 0;  // bricks along x and y
  static constexpr std::uint16_t kNone = 0xffff;
  // Cells are stored in bricks of 4 x 4 x 4 (128 bytes), so that the cells near a query, which
  // the next queries of a surface read, share a few cache lines.
  std::size_t index(unsigned x, unsigned y, unsigned z) const {
    const std::size_t brick = (std::size_t(z >> 2) * by_ + (y >> 2)) * bx_ + (x >> 2);
    return brick * 64 + ((z & 3u) << 4 | (y & 3u) << 2 | (x & 3u));
  }
  std::vector<std::uint16_t> cells_;
};

}  // namespace ti::skeleton
