#include "voxel_merge.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"

namespace ti::fusion {

namespace {

constexpr int kMaxAxisBits = 21;

int bits_for(std::int64_t range) {
  int b = 0;
  while (b < 63 && (std::int64_t(1) << b) <= range)
    ++b;
  return b;
}

}  // namespace

// Long as one piece: keys, sort and runs over the same buffers, hot on every fused frame.
void VoxelMerger::merge(const core::PointCloud& in, double voxel_m, core::PointCloud& out) {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m))
    throw core::Error("voxel merge: the voxel size must be a positive number of metres, not " +
                      std::to_string(voxel_m));
  const std::size_t n = in.size();
  const bool has_cluster = in.has_cluster();
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw core::Error("voxel merge: more than 2^32 points");
  const std::span<const float> xyz = in.xyz();

  // Voxel coordinates of the finite points, and their range.
  grid_.compute(xyz, voxel_m, double(1 << 30));
  order_ = grid_.points;
  const std::array<std::int64_t, 3>& lo = grid_.lo;
  const std::array<std::int64_t, 3>& hi = grid_.hi;
  const std::size_t m = order_.size();
  out.set_has_cluster(has_cluster);
  if (m == 0) {
    out.resize(0);
    return;
  }

  // Key: y major, then z, then x.
  std::array<int, 3> bits{};
  for (int a = 0; a < 3; ++a) {
    bits[a] = bits_for(hi[a] - lo[a]);
    if (bits[a] > kMaxAxisBits)
      throw core::Error("voxel merge: the cloud spans " + std::to_string(hi[a] - lo[a] + 1) +
                        " voxels of " + std::to_string(voxel_m) + " m along an axis (at most " +
                        std::to_string(1 << kMaxAxisBits) + ")");
  }
  const int shift_z = bits[0], shift_y = bits[0] + bits[2];
  const int total_bits = bits[0] + bits[1] + bits[2];
  keys_.resize(m);
  for (std::size_t j = 0; j < m; ++j) {
    const std::array<std::int32_t, 3>& c = grid_.cell[order_[j]];
    keys_[j] = std::uint64_t(c[0] - lo[0]) | (std::uint64_t(c[2] - lo[2]) << shift_z) |
               (std::uint64_t(c[1] - lo[1]) << shift_y);
  }

  // Stable radix sort of (key, point index).
  sorter_.sort(keys_, order_, total_bits);

  // One point per run of equal keys.
  std::size_t voxels = 1;
  for (std::size_t j = 1; j < m; ++j)
    voxels += keys_[j] != keys_[j - 1];
  out.resize(voxels);
  float* oxyz = out.xyz().data();
  std::uint8_t* orgb = out.rgb().data();
  std::uint8_t* olabel = has_cluster ? out.clusters().data() : nullptr;
  const std::span<const std::uint8_t> rgb = in.rgb();
  const std::span<const std::uint8_t> labels = in.clusters();
  std::size_t v = 0;
  for (std::size_t j = 0; j < m;) {
    std::size_t e = j + 1;
    while (e < m && keys_[e] == keys_[j])
      ++e;
    double sx = 0, sy = 0, sz = 0;
    std::uint32_t sr = 0, sg = 0, sb = 0;
    std::uint8_t best = 0, run_label = 0;
    std::size_t best_count = 0, run_count = 0;
    for (std::size_t q = j; q < e; ++q) {
      const std::size_t i = order_[q];
      sx += xyz[3 * i];
      sy += xyz[3 * i + 1];
      sz += xyz[3 * i + 2];
      sr += rgb[3 * i];
      sg += rgb[3 * i + 1];
      sb += rgb[3 * i + 2];
      if (has_cluster) {
        // Points keep their input order within a voxel, and the input holds each cluster's points
        // together, so counting runs counts clusters.
        const std::uint8_t l = labels[i];
        run_count = (q == j || l != run_label) ? 1 : run_count + 1;
        run_label = l;
        if (run_count > best_count) {
          best_count = run_count;
          best = l;
        }
      }
    }
    const std::size_t k = e - j;
    const double inv_k = 1.0 / double(k);
    oxyz[3 * v] = float(sx * inv_k);
    oxyz[3 * v + 1] = float(sy * inv_k);
    oxyz[3 * v + 2] = float(sz * inv_k);
    const std::uint32_t half = std::uint32_t(k / 2);
    orgb[3 * v] = std::uint8_t((sr + half) / k);
    orgb[3 * v + 1] = std::uint8_t((sg + half) / k);
    orgb[3 * v + 2] = std::uint8_t((sb + half) / k);
    if (olabel)
      olabel[v] = best;
    ++v;
    j = e;
  }
}

}  // namespace ti::fusion
