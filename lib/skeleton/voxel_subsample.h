// "Cluster Q": a cloud reduced to one representative point per occupied voxel (the mean of the
// points in it), the few thousand points the tracker fits to. Voxels are cells of a grid fixed in
// the world (edge `voxel_m`, aligned with the origin), so a still surface gives the same points
// every frame. Optionally remembers each input point's voxel, so that labels found for the
// representatives can be handed back to every point.
//
// Thread-safety: one VoxelSubsampler per thread (it keeps its hash table between calls).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/point_cloud.h"

namespace ti::skeleton {

class VoxelSubsampler {
 public:
  // Points that are not finite are skipped (their voxel is kNone). Throws core::Error when
  // voxel_m is not positive.
  void run(const core::PointCloud& cloud, double voxel_m) { run(cloud.xyz(), voxel_m); }
  // The same for interleaved x, y, z floats.
  void run(std::span<const float> xyz, double voxel_m);

  static constexpr std::uint32_t kNone = 0xffffffffu;
  // The representatives, in the order their voxels were first met.
  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  // Per representative, how many input points it stands for.
  const std::vector<float>& counts() const { return counts_; }
  // Per input point, the index of its representative (or kNone).
  const std::vector<std::uint32_t>& voxel_of_point() const { return voxel_of_point_; }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t stamp = 0;
    std::uint32_t index = 0;
  };
  std::vector<Slot> table_;
  std::uint32_t stamp_ = 0;
  std::vector<Eigen::Vector3f> points_;
  std::vector<float> counts_;
  std::vector<std::uint32_t> voxel_of_point_;
};

}  // namespace ti::skeleton
