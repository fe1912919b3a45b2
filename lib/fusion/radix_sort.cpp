#include "radix_sort.h"

#include <algorithm>

namespace ti::fusion {

void KeySorter::sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values,
                     int bits) {
  constexpr int kDigitBits = 11;
  const std::size_t m = keys.size();
  keys_tmp_.resize(m);
  values_tmp_.resize(m);
  count_.resize(std::size_t(1) << kDigitBits);
  const std::uint64_t mask = (std::uint64_t(1) << kDigitBits) - 1;
  for (int shift = 0; shift < bits; shift += kDigitBits) {
    std::fill(count_.begin(), count_.end(), 0u);
    for (std::size_t j = 0; j < m; ++j)
      ++count_[(keys[j] >> shift) & mask];
    std::uint32_t sum = 0;
    for (auto& c : count_) {
      const std::uint32_t t = c;
      c = sum;
      sum += t;
    }
    for (std::size_t j = 0; j < m; ++j) {
      const std::uint32_t slot = count_[(keys[j] >> shift) & mask]++;
      keys_tmp_[slot] = keys[j];
      values_tmp_[slot] = values[j];
    }
    keys.swap(keys_tmp_);
    values.swap(values_tmp_);
  }
}

}  // namespace ti::fusion
