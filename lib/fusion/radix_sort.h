// Grouping points by grid cell in O(n) (voxel_merge.cpp, outliers.cpp): every point's cell, and a
// stable least-significant-digit radix sort of (key, index) pairs.
// Thread-safety: value types with scratch buffers; one per thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::fusion {

// The cells (floor(x / cell), per axis) of the points of an xyz array (3 floats per point).
struct GridCells {
  std::vector<std::array<std::int32_t, 3>> cell;  // per point; valid for the listed points
  std::vector<std::uint32_t> points;              // points with a cell, ascending
  std::array<std::int64_t, 3> lo{}, hi{};         // range of their cells (when there are any)

  // Points that are not finite, or beyond `limit` cells from the origin on an axis, get no
  // cell (limit <= 2^31).
  void compute(std::span<const float> xyz, double cell_m, double limit);
};

class KeySorter {
 public:
  // Sorts keys[] ascending (stably) and applies the same permutation to values[]. Keys must be
  // below 2^bits; the sort makes one pass per 11 bits.
  void sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values, int bits);

 private:
  std::vector<std::uint64_t> keys_tmp_;
  std::vector<std::uint32_t> values_tmp_;
  std::vector<std::uint32_t> count_;
};

}  // namespace ti::fusion
