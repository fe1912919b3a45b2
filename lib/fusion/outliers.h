// Statistical outlier removal (PCL's pcl::StatisticalOutlierRemoval): a point whose mean
// distance to its k nearest neighbours exceeds the mean of that quantity over the cloud by more
// than `stddev_mult` standard deviations is an outlier. Stray stereo mismatches floating off the
// body are what it removes; on a clean cloud it removes the few points of thin edges.
//
// PCL lives in this one translation unit (its headers compile slowly).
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
// neighbours < 1 or a threshold that is not finite.
std::vector<std::uint32_t> statistical_inliers(const core::PointCloud& cloud,
                                               const OutlierOptions& options);

// Keeps the points at `indices` (ascending), in order.
void keep_points(core::PointCloud& cloud, const std::vector<std::uint32_t>& indices);

}  // namespace ti::fusion
