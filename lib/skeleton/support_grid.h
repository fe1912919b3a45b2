// Which links the points near a place were matched to: a dense grid over the frame's cluster Q
// (cells of Q's voxel size) whose cells hold a bit per link, set for every point of Q in the cell
// that a correspondence pass matched to that link. The tracker asks it, for every sampled model
// point of every link, whether a point matched to that very link lies in the model point's cell
// or one of the 26 around it: a link placed on points another link explains better (a forearm
// lying on the chest, one leg on the other's points) is then charged for its model, as a link
// placed where nothing was seen is.
//
// Links share bits beyond 64 (link % 64), which can only make a model point count as supported.
//
// Thread-safety: one grid per thread.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "occupancy_grid.h"

namespace ti::skeleton {

class SupportGrid {
 public:
  // The grid over `points` (Q) with cells of `cell_m`, every cell empty. Returns false (and keeps
  // no grid: nothing is supported) when the box would need more than `max_cells` cells.
  bool build(std::span<const Eigen::Vector3f> points, double cell_m,
             std::size_t max_cells = std::size_t(1) << 23) {
    nx_ = ny_ = nz_ = 0;
    cell_of_.assign(points.size(), kNone);
    Eigen::Vector3f lo, hi;
    if (!finite_bounds(points, lo, hi) || !(cell_m > 0))
      return false;
    inv_cell_ = float(1 / cell_m);
    origin_ = lo - Eigen::Vector3f::Constant(float(cell_m));  // a cell of margin on every side
    const Eigen::Vector3f n = ((hi - origin_) * inv_cell_).array().floor() + 2;
    if (double(n.x()) * double(n.y()) * double(n.z()) > double(max_cells))
      return false;
    nx_ = unsigned(n.x());
    ny_ = unsigned(n.y());
    nz_ = unsigned(n.z());
    masks_.assign(std::size_t(nx_) * ny_ * nz_, 0);
    for (std::size_t i = 0; i < points.size(); ++i)
      if (points[i].allFinite())
        cell_of_[i] = std::uint32_t(index(cell(points[i])));
    return true;
  }

  // Point i of Q matched to `link` (-1: to none).
  void mark(std::size_t i, int link) {
    if (link >= 0 && cell_of_[i] != kNone)
      masks_[cell_of_[i]] |= std::uint64_t(1) << (unsigned(link) & 63);
  }
  // Forgets the marks of points i (all of them: clear(all)).
  void clear(std::size_t i) {
    if (cell_of_[i] != kNone)
      masks_[cell_of_[i]] = 0;
  }

  // Whether a point matched to `link` lies in p's cell or one around it.
  bool supported(const Eigen::Vector3f& p, int link) const {
    if (nx_ == 0)
      return false;
    const Eigen::Vector3f c = (p - origin_) * inv_cell_;
    if (!(c.x() >= 1 && c.y() >= 1 && c.z() >= 1))
      return false;
    const auto x = unsigned(c.x()), y = unsigned(c.y()), z = unsigned(c.z());
    if (x + 1 >= nx_ || y + 1 >= ny_ || z + 1 >= nz_)
      return false;
    const std::uint64_t bit = std::uint64_t(1) << (unsigned(link) & 63);
    for (unsigned dz = z - 1; dz <= z + 1; ++dz)
      for (unsigned dy = y - 1; dy <= y + 1; ++dy) {
        const std::size_t row = (std::size_t(dz) * ny_ + dy) * nx_;
        if ((masks_[row + x - 1] | masks_[row + x] | masks_[row + x + 1]) & bit)
          return true;
      }
    return false;
  }

 private:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  Eigen::Vector3<unsigned> cell(const Eigen::Vector3f& p) const {
    const Eigen::Vector3f c = (p - origin_) * inv_cell_;
    return {unsigned(c.x()), unsigned(c.y()), unsigned(c.z())};
  }
  std::size_t index(const Eigen::Vector3<unsigned>& c) const {
    return (std::size_t(c.z()) * ny_ + c.y()) * nx_ + c.x();
  }

  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 0;
  unsigned nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint64_t> masks_;
  std::vector<std::uint32_t> cell_of_;  // per point of Q: its cell
};

}  // namespace ti::skeleton
