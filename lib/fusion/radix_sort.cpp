#include "radix_sort.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ti::fusion {

void GridCells::compute(std::span<const float> xyz, double cell_m, double limit) {
  const std::size_t n = xyz.size() / 3;
  const double inv = 1.0 / cell_m;
  cell.resize(n);
  points.clear();
  points.reserve(n);
  lo.fill(std::numeric_limits<std::int64_t>::max());
  hi.fill(std::numeric_limits<std::int64_t>::min());
  for (std::size_t i = 0; i < n; ++i) {
    std::array<double, 3> c;
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::floor(double(xyz[3 * i + a]) * inv);
      ok = ok && std::abs(c[a]) < limit;  // also false for NaN
    }
    if (!ok)
      continue;
    for (int a = 0; a < 3; ++a) {
      cell[i][a] = std::int32_t(c[a]);
      lo[a] = std::min<std::int64_t>(lo[a], cell[i][a]);
      hi[a] = std::max<std::int64_t>(hi[a], cell[i][a]);
    }
    points.push_back(std::uint32_t(i));
  }
}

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
