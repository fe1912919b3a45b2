// A stable least-significant-digit radix sort of (key, index) pairs, for grouping points by
// grid cell in O(n) (voxel_merge.cpp, outliers.cpp).
// Thread-safety: a value type with scratch buffers; one per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ti::fusion {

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
