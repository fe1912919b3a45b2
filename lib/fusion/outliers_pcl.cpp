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
  // Non-finite points are dropped first, as statistical_inliers() drops them.
  const std::span<const float> xyz = cloud.xyz();
  std::vector<std::uint32_t> finite;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (std::isfinite(xyz[3 * i]) && std::isfinite(xyz[3 * i + 1]) && std::isfinite(xyz[3 * i + 2]))
      finite.push_back(std::uint32_t(i));
  if (finite.size() <= std::size_t(options.neighbours))
    return finite;  // too few points to say what is normal
  auto pcl_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl_cloud->resize(finite.size());
  for (std::size_t j = 0; j < finite.size(); ++j) {
    const std::size_t i = finite[j];
    (*pcl_cloud)[j] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  }
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> filter;
  filter.setInputCloud(pcl_cloud);
  filter.setMeanK(options.neighbours);
  filter.setStddevMulThresh(options.stddev_mult);
  pcl::Indices indices;
  filter.filter(indices);
  std::sort(indices.begin(), indices.end());
  std::vector<std::uint32_t> kept;
  kept.reserve(indices.size());
  for (const auto j : indices)
    kept.push_back(finite[std::size_t(j)]);
  return kept;
}

}  // namespace ti::fusion
