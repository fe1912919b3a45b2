// Nearest-neighbour search in a point set that changes every call (a few thousand points): the
// points bucketed on a dense grid (counting sort), searched ring by ring outwards from the
// query's cell until no nearer point can exist.
//
// Thread-safety: one PointGrid per thread; queries are const.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::skeleton {

class PointGrid {
 public:
  // Rebuilds the grid over `points` (kept by reference: they must outlive the queries). Cells
  // grow when the points' box would need more than `max_cells` of edge `cell_m`.
  void build(std::span<const Eigen::Vector3f> points, float cell_m,
             std::size_t max_cells = std::size_t(1) << 20);
  // Index of the point nearest to q within max_m, or -1.
  int nearest(const Eigen::Vector3f& q, float max_m) const;
  bool empty() const { return points_.empty(); }

 private:
  std::span<const Eigen::Vector3f> points_;
  Eigen::Vector3f lo_ = Eigen::Vector3f::Zero();
  float cell_ = 1, inv_ = 1;
  int n_[3] = {0, 0, 0};
  std::vector<std::uint32_t> start_, order_;
};

}  // namespace ti::skeleton
