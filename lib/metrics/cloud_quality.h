// Quality of a decoded point cloud against its reference, in the MPEG point-cloud sense
// (docs/metrics.md):
//
// - point-to-point geometry error (D1): every point of one cloud is matched to its nearest
//   neighbour in the other; the mean squared distance each way, and the symmetric one is the
//   larger of the two. PSNR_D1 = 10 log10(3 p^2 / MSE), with the peak p the largest edge of the
//   reference's bounding box unless one is given (MPEG's pc_error puts the voxel grid's size
//   there, and the factor 3 for the three coordinates);
// - colour PSNR: the same matches, the squared difference of the matched colours, per channel of
//   luma (BT.709 Y) and of R, G, B, peak 255; symmetric = the worse direction;
// - nearest-neighbour distances (test -> reference and back): mean and 95th percentile.
//
// Both clouds' non-finite points are left out.
//
// Thread-safety: pure functions; a NearestNeighbours index is immutable after construction.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/point_cloud.h"

namespace ti::metrics {

// Exact nearest-neighbour queries on a fixed point set (a k-d tree, nanoflann).
class NearestNeighbours {
 public:
  explicit NearestNeighbours(std::span<const Eigen::Vector3f> points);
  ~NearestNeighbours();
  NearestNeighbours(NearestNeighbours&&) noexcept;
  NearestNeighbours& operator=(NearestNeighbours&&) noexcept;

  bool empty() const;
  // Index (into the points given) of the point nearest to q and its squared distance; -1 when
  // the set is empty.
  int nearest(const Eigen::Vector3f& q, float* distance2_m2 = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One direction of the matching: every point of `from` to its nearest in `to`.
struct DirectionalError {
  std::size_t points = 0;
  double geometry_mse_m2 = 0;  // mean squared distance
  double mean_distance_m = 0, p95_distance_m = 0, max_distance_m = 0;
  double luma_mse = 0;  // BT.709 Y, 0-255 scale
  double rgb_mse = 0;   // mean over R, G, B
};

struct CloudQuality {
  DirectionalError test_to_reference, reference_to_test;
  double peak_m = 0;  // the peak used
  // Symmetric figures: the worse direction. +infinity when identical.
  double d1_psnr_db = 0, luma_psnr_db = 0, rgb_psnr_db = 0;
};

// Throws core::Error when either cloud has no finite point, or for a peak that is negative or
// not finite (0: the reference's largest bounding-box edge).
CloudQuality cloud_quality(const core::PointCloud& reference, const core::PointCloud& test,
                           double peak_m = 0);

// 10 log10(peak^2 / mse), +infinity for mse 0.
double psnr_db(double mse, double peak);

}  // namespace ti::metrics
