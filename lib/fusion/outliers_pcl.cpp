#include "outliers.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::fusion {

std::vector<std::uint32_t> statistical_inliers_pcl(const core::PointCloud& cloud,
                                                   const OutlierOptions& options) {
  if (options.neighbours < 1)
    throw core::Error("outlier removal: needs at least 1 neighbour, not " +
                      std::to_string(options.neighbours));
  if (!std::isfinite(options.stddev_mult))
    throw core::Error("outlier removal: the threshold must be a finite number of deviations");
  std::vector<std::uint32_t> kept;
  const std::size_t n = cloud.size();
  if (n <= std::size_t(options.neighbours)) {
    // Too few points to say what is normal: keep them all.
    kept.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      kept[i] = std::uint32_t(i);
    return kept;
  }
  auto pcl_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl_cloud->resize(n);
  const std::span<const float> xyz = cloud.xyz();
  for (std::size_t i = 0; i < n; ++i)
    (*pcl_cloud)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> filter;
  filter.setInputCloud(pcl_cloud);
  filter.setMeanK(options.neighbours);
  filter.setStddevMulThresh(options.stddev_mult);
  pcl::Indices indices;
  filter.filter(indices);
  std::sort(indices.begin(), indices.end());
  kept.reserve(indices.size());
  for (const auto i : indices)
    kept.push_back(std::uint32_t(i));
  return kept;
}

}  // namespace ti::fusion
