#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "outliers.h"
#include "radix_sort.h"

namespace ti::fusion {

namespace {

constexpr double kCellM = 0.01;  // grid cell: a few fused points per cell on a body surface
constexpr int kAxisBits = 21;
constexpr std::uint64_t kAxisMask = (std::uint64_t(1) << kAxisBits) - 1;
constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
// Rings searched cell by cell; a point whose neighbours are farther (a stray point) is finished
// by scanning the list of occupied cells instead, which costs the same at any distance.
constexpr std::int64_t kMaxRing = 6;
// Bounds computed in double are compared with squared distances computed in float: a cell or
// ring is only given up when its bound exceeds the k-th distance by more than float rounding.
constexpr double kSlack = 1.0 - 1e-5;

void check(const OutlierOptions& options) {
  if (options.neighbours < 1)
    throw core::Error("outlier removal: needs at least 1 neighbour, not " +
                      std::to_string(options.neighbours));
  if (!std::isfinite(options.stddev_mult))
    throw core::Error("outlier removal: the threshold must be a finite number of deviations");
}

std::uint64_t pack(std::int64_t i, std::int64_t j, std::int64_t k) {
  return std::uint64_t(i) | (std::uint64_t(j) << kAxisBits) | (std::uint64_t(k) << 2 * kAxisBits);
}

std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 31;
  x *= 0x7fb5d329728ea185ULL;
  x ^= x >> 27;
  return x;
}

// Occupied cells -> their run of points in the sorted order (open addressing).
class CellTable {
 public:
  struct Cell {
    std::uint64_t key;
    std::array<std::uint32_t, 2> run;
  };
  void build(const std::vector<std::uint64_t>& sorted_keys) {
    std::size_t cells = 0;
    for (std::size_t j = 0; j < sorted_keys.size(); ++j)
      cells += j == 0 || sorted_keys[j] != sorted_keys[j - 1];
    std::size_t capacity = 16;
    while (capacity < 2 * cells)
      capacity *= 2;
    mask_ = capacity - 1;
    keys_.assign(capacity, kEmpty);
    runs_.assign(capacity, {0, 0});
    for (std::size_t j = 0; j < sorted_keys.size();) {
      std::size_t e = j + 1;
      while (e < sorted_keys.size() && sorted_keys[e] == sorted_keys[j])
        ++e;
      std::size_t slot = mix(sorted_keys[j]) & mask_;
      while (keys_[slot] != kEmpty)
        slot = (slot + 1) & mask_;
      keys_[slot] = sorted_keys[j];
      runs_[slot] = {std::uint32_t(j), std::uint32_t(e)};
      cells_.push_back({sorted_keys[j], runs_[slot]});
      j = e;
    }
  }
  // [begin, end) of the cell's points, or an empty run.
  std::array<std::uint32_t, 2> find(std::uint64_t key) const {
    for (std::size_t slot = mix(key) & mask_;; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key)
        return runs_[slot];
      if (keys_[slot] == kEmpty)
        return {0, 0};
    }
  }
  const std::vector<Cell>& cells() const { return cells_; }

 private:
  std::size_t mask_ = 0;
  std::vector<std::uint64_t> keys_;
  std::vector<std::array<std::uint32_t, 2>> runs_;
  std::vector<Cell> cells_;
};

std::array<std::int64_t, 3> unpack(std::uint64_t key) {
  return {std::int64_t(key & kAxisMask), std::int64_t((key >> kAxisBits) & kAxisMask),
          std::int64_t(key >> 2 * kAxisBits)};
}

}  // namespace

// Long as one piece: PCL's steps in PCL's order, so that the inliers match its point for point.
std::vector<std::uint32_t> statistical_inliers(const core::PointCloud& cloud,
                                               const OutlierOptions& options) {
  check(options);
  const std::size_t n = cloud.size();
  const std::span<const float> xyz = cloud.xyz();
  const std::size_t k = std::size_t(options.neighbours);
  GridCells grid;
  grid.compute(xyz, kCellM, double(1 << 20));
  const std::vector<std::uint32_t>& finite = grid.points;
  const std::vector<std::array<std::int32_t, 3>>& cell = grid.cell;
  const std::array<std::int64_t, 3>& lo = grid.lo;
  const std::array<std::int64_t, 3>& hi = grid.hi;
  if (finite.size() <= k)
    return finite;  // too few points to say what is normal

  // Points sorted by cell.
  std::vector<std::uint64_t> keys(finite.size());
  for (std::size_t j = 0; j < finite.size(); ++j) {
    const auto& c = cell[finite[j]];
    keys[j] = pack(c[0] - lo[0], c[1] - lo[1], c[2] - lo[2]);
  }
  std::vector<std::uint32_t> order = finite;
  KeySorter sorter;
  sorter.sort(keys, order, 3 * kAxisBits);
  CellTable table;
  table.build(keys);
  std::vector<float> sorted_xyz(3 * order.size());
  for (std::size_t j = 0; j < order.size(); ++j)
    for (int a = 0; a < 3; ++a)
      sorted_xyz[3 * j + a] = xyz[3 * order[j] + a];
  const std::int64_t max_ring = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});

  // Per point (in sorted order) the mean distance to its k nearest other points.
  std::vector<float> mean_distance(n);  // by point index
  std::vector<float> heap;              // the k smallest squared distances so far, max-heap
  heap.reserve(k);
  for (std::size_t q = 0; q < order.size(); ++q) {
    const float px = sorted_xyz[3 * q], py = sorted_xyz[3 * q + 1], pz = sorted_xyz[3 * q + 2];
    const auto& c = cell[order[q]];
    const std::int64_t ci = c[0] - lo[0], cj = c[1] - lo[1], ck = c[2] - lo[2];
    heap.clear();
    auto scan = [&](const std::array<std::uint32_t, 2>& run) {
      for (std::uint32_t s = run[0]; s < run[1]; ++s) {
        if (s == q)
          continue;
        const float dx = sorted_xyz[3 * s] - px, dy = sorted_xyz[3 * s + 1] - py,
                    dz = sorted_xyz[3 * s + 2] - pz;
        const float d2 = dx * dx + dy * dy + dz * dz;
        if (heap.size() < k) {
          heap.push_back(d2);
          std::push_heap(heap.begin(), heap.end());
        } else if (d2 < heap.front()) {
          std::pop_heap(heap.begin(), heap.end());
          heap.back() = d2;
          std::push_heap(heap.begin(), heap.end());
        }
      }
    };
    // Position of the point in grid units, relative to the grid's corner.
    const double gx = double(px) / kCellM - double(lo[0]), gy = double(py) / kCellM - double(lo[1]),
                 gz = double(pz) / kCellM - double(lo[2]);
    auto gap = [](double g, std::int64_t c) {
      return g < double(c) ? double(c) - g : (g > double(c + 1) ? g - double(c + 1) : 0.0);
    };
    auto visit = [&](std::int64_t i, std::int64_t j, std::int64_t kk) {
      if (i < 0 || j < 0 || kk < 0 || i > hi[0] - lo[0] || j > hi[1] - lo[1] || kk > hi[2] - lo[2])
        return;
      if (heap.size() == k) {
        // Skip a cell that cannot hold a nearer point, before looking it up.
        const double dx = gap(gx, i), dy = gap(gy, j), dz = gap(gz, kk);
        if ((dx * dx + dy * dy + dz * dz) * kCellM * kCellM * kSlack >= double(heap.front()))
          return;
      }
      scan(table.find(pack(i, j, kk)));
    };
    // Ring r: the cells at Chebyshev distance r from the point's cell.
    bool done = false;
    for (std::int64_t r = 0; r <= std::min(max_ring, kMaxRing) && !done; ++r) {
      for (std::int64_t kk = ck - r; kk <= ck + r; ++kk)
        for (std::int64_t j = cj - r; j <= cj + r; ++j) {
          if (std::abs(kk - ck) == r || std::abs(j - cj) == r) {
            for (std::int64_t i = ci - r; i <= ci + r; ++i)
              visit(i, j, kk);
          } else {
            visit(ci - r, j, kk);
            if (r > 0)
              visit(ci + r, j, kk);
          }
        }
      // Everything nearer than the cube's nearest face has been seen.
      const double reach =
          std::min({gx - double(ci - r), double(ci + r + 1) - gx, gy - double(cj - r),
                    double(cj + r + 1) - gy, gz - double(ck - r), double(ck + r + 1) - gz}) *
          kCellM;
      done = heap.size() == k && double(heap.front()) <= reach * reach * kSlack;
    }
    if (!done) {
      // The occupied cells beyond the rings, each skipped when it cannot hold a nearer point.
      for (const CellTable::Cell& cell_entry : table.cells()) {
        const auto [i, j, kk] = unpack(cell_entry.key);
        const std::int64_t ring = std::max({std::abs(i - ci), std::abs(j - cj), std::abs(kk - ck)});
        if (ring <= kMaxRing)
          continue;
        const double bound = double(ring - 1) * kCellM;
        if (heap.size() == k && bound * bound * kSlack >= double(heap.front()))
          continue;
        scan(cell_entry.run);
      }
    }
    // As PCL sums them: float square roots, nearest first, into a double.
    std::sort_heap(heap.begin(), heap.end());
    double sum = 0;
    for (const float d2 : heap)
      sum += std::sqrt(d2);
    mean_distance[order[q]] = float(sum / double(k));
  }

  // As PCL: mean and sample standard deviation of the mean distances, summed in the points'
  // order (the squares in float, as PCL computes them); keep the points within the threshold.
  double sum = 0, sq_sum = 0;
  for (const std::uint32_t i : finite) {
    const float d = mean_distance[i];
    sum += d;
    sq_sum += d * d;
  }
  const double count = double(finite.size());
  const double mean = sum / count;
  const double variance = (sq_sum - sum * sum / count) / (count - 1);
  const double threshold = mean + options.stddev_mult * std::sqrt(variance);
  std::vector<std::uint32_t> kept;
  kept.reserve(finite.size());
  for (const std::uint32_t i : finite)
    if (!(mean_distance[i] > threshold))
      kept.push_back(i);
  return kept;
}

void keep_points(core::PointCloud& cloud, const std::vector<std::uint32_t>& indices) {
  std::span<float> xyz = cloud.xyz();
  std::span<std::uint8_t> rgb = cloud.rgb();
  std::span<std::uint8_t> labels = cloud.clusters();
  std::size_t k = 0;
  for (const std::uint32_t i : indices) {
    if (i >= cloud.size())
      throw core::Error("keep_points: index " + std::to_string(i) + " of a cloud of " +
                        std::to_string(cloud.size()) + " points");
    for (int a = 0; a < 3; ++a) {
      xyz[3 * k + a] = xyz[3 * i + a];
      rgb[3 * k + a] = rgb[3 * i + a];
    }
    if (cloud.has_cluster())
      labels[k] = labels[i];
    ++k;
  }
  cloud.resize(k);
}

}  // namespace ti::fusion
