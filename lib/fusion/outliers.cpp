#include "outliers.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::fusion {

std::vector<std::uint32_t> statistical_inliers(const core::PointCloud& cloud,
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
