// Merging a cloud on a voxel grid: all points in one voxel become one point at their mean
// position, with their mean colour and the cluster index of the cluster that contributed most of
// them. This is what removes the overlap between clusters that see the same surface.
//
// The grid is fixed in the world (voxel (i, j, k) covers [i s, (i + 1) s) x ...), so a surface
// that does not move is merged the same way in every frame. Points are grouped by sorting their
// voxel keys (a stable radix sort: O(n), no hash table), so the output is ordered by voxel
// (y, then z, then x) and within a voxel the input order decides ties: the earlier cluster wins.
// Non-finite points are dropped.
//
// Thread-safety: one VoxelMerger per thread (it keeps scratch buffers).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/point_cloud.h"
#include "radix_sort.h"

namespace ti::fusion {

class VoxelMerger {
 public:
  // Replaces `out` with the merged `in` (out keeps a cluster array when in has one). Throws
  // core::Error when voxel_m is not positive and finite, or when the cloud spans more than 2^21
  // voxels along an axis.
  void merge(const core::PointCloud& in, double voxel_m, core::PointCloud& out);

 private:
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> order_;
  KeySorter sorter_;
  GridCells grid_;
};

}  // namespace ti::fusion
