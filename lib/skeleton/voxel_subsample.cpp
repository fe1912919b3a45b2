#include "voxel_subsample.h"

#include <bit>
#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::skeleton {

void VoxelSubsampler::run(std::span<const float> xyz, double voxel_m) {
  if (!(voxel_m > 0))
    throw core::Error("voxel subsample: the voxel edge " + std::to_string(voxel_m) +
                      " m must be positive");
  const std::size_t n = xyz.size() / 3;
  const std::size_t want = std::bit_ceil(std::max<std::size_t>(1024, 2 * n));
  if (table_.size() < want) {
    table_.assign(want, Slot{});
    stamp_ = 0;
  }
  if (++stamp_ == 0) {  // the stamp wrapped: clear once every 4 billion calls
    std::fill(table_.begin(), table_.end(), Slot{});
    stamp_ = 1;
  }
  const std::size_t mask = table_.size() - 1;
  points_.clear();
  counts_.clear();
  voxel_of_point_.resize(n);
  const float inv = float(1 / voxel_m);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    const Eigen::Vector3f c = p * inv;
    // Keys of 21 bits per axis cover +-10 km at 1 cm; farther points share voxels harmlessly.
    if (!(std::abs(c.x()) < 1e6f && std::abs(c.y()) < 1e6f && std::abs(c.z()) < 1e6f)) {
      voxel_of_point_[i] = kNone;
      continue;
    }
    const auto ix = std::uint64_t(std::int64_t(std::floor(c.x())) + (1 << 20)) & 0x1fffff;
    const auto iy = std::uint64_t(std::int64_t(std::floor(c.y())) + (1 << 20)) & 0x1fffff;
    const auto iz = std::uint64_t(std::int64_t(std::floor(c.z())) + (1 << 20)) & 0x1fffff;
    const std::uint64_t key = ix | (iy << 21) | (iz << 42);
    std::size_t h = std::size_t((key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
    while (table_[h].stamp == stamp_ && table_[h].key != key)
      h = (h + 1) & mask;
    Slot& s = table_[h];
    if (s.stamp != stamp_) {
      s.stamp = stamp_;
      s.key = key;
      s.index = std::uint32_t(points_.size());
      points_.push_back(Eigen::Vector3f::Zero());
      counts_.push_back(0);
    }
    points_[s.index] += p;
    counts_[s.index] += 1;
    voxel_of_point_[i] = s.index;
  }
  for (std::size_t v = 0; v < points_.size(); ++v)
    points_[v] /= counts_[v];
}

}  // namespace ti::skeleton
