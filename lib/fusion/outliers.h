// Statistical outlier removal, as PCL's pcl::StatisticalOutlierRemoval defines it: a point whose
// mean distance to its k nearest neighbours exceeds the mean of that quantity over the cloud by
// more than `stddev_mult` standard deviations (the sample standard deviation) is an outlier.
// Stray stereo mismatches floating off the body are what it removes; on a clean cloud it
// removes the few points of thin edges.
//
// statistical_inliers() finds the neighbours exactly on a uniform grid of cells (the points
// sorted by cell, the cells found by hashing) and takes about half the time of PCL's filter with
// its k-d tree (some 270 against 540 ms on a fused stereo frame of 113,000 points,
// tests/bench/bench_fusion.cpp): still far too slow for every frame of a live stream, which is
// why the removal is optional;
// statistical_inliers_pcl() is PCL's filter itself, the reference the tests compare with. PCL
// lives in outliers_pcl.cpp alone (its headers compile slowly).
// Thread-safety: reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/point_cloud.h"

namespace ti::fusion {

struct OutlierOptions {
  int neighbours = 8;        // k
  double stddev_mult = 2.0;  // threshold in standard deviations
  friend bool operator==(const OutlierOptions&, const OutlierOptions&) = default;
};

// Indices of the points of `cloud` that are kept, ascending. Throws core::Error for
// neighbours < 1 or a threshold that is not finite. Non-finite points (and points beyond 10 km)
// are removed; when at most `neighbours` points remain, they are all kept (there is nothing to
// compare with). The sums are formed in PCL's order and precision, so that the same points are
// kept.
std::vector<std::uint32_t> statistical_inliers(const core::PointCloud& cloud,
                                               const OutlierOptions& options);
// The same through pcl::StatisticalOutlierRemoval (non-finite points dropped first).
std::vector<std::uint32_t> statistical_inliers_pcl(const core::PointCloud& cloud,
                                                   const OutlierOptions& options);

// Keeps the points at `indices` (ascending), in order.
void keep_points(core::PointCloud& cloud, const std::vector<std::uint32_t>& indices);

}  // namespace ti::fusion
