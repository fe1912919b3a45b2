// PCL's octree point cloud compression as a baseline (cloud_codec.h). PCL's headers compile
// slowly: this is the only file of the benchmark that includes them.
#include <pcl/compression/octree_pointcloud_compression.h>
#include <pcl/point_types.h>

#include <sstream>
#include <stdexcept>

#include "cloud_codec.h"

namespace ti::bench {
namespace {

using Compression = pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB>;

pcl::io::compression_Profiles_e profile_of(const std::string& r) {
  if (r == "low")
    return pcl::io::LOW_RES_ONLINE_COMPRESSION_WITH_COLOR;
  if (r == "med")
    return pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR;
  if (r == "high")
    return pcl::io::HIGH_RES_ONLINE_COMPRESSION_WITH_COLOR;
  throw std::invalid_argument("PCL octree profile '" + r + "': low, med or high");
}

class PclOctreeCodec : public CloudCodec {
 public:
  explicit PclOctreeCodec(const std::string& resolution)
      : resolution_(resolution),
        encoder_(profile_of(resolution), false),
        decoder_(pcl::io::MANUAL_CONFIGURATION, false) {}
  std::string name() const override { return "PCL octree"; }
  std::string setting() const override { return resolution_ + " res, online, colour"; }

  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
    cloud->reserve(frame.cloud.size());
    for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
      pcl::PointXYZRGB p;
      const Eigen::Vector3f x = frame.cloud.position(i);
      const core::Rgb8 c = frame.cloud.colour(i);
      p.x = x.x();
      p.y = x.y();
      p.z = x.z();
      p.r = c.r;
      p.g = c.g;
      p.b = c.b;
      cloud->push_back(p);
    }
    std::stringstream s;
    encoder_.encodePointCloud(cloud, s);
    const std::string bytes = s.str();
    return {bytes.begin(), bytes.end()};
  }

  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    std::stringstream s(std::string(bytes.begin(), bytes.end()));
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
    decoder_.decodePointCloud(s, cloud);
    core::PointCloud out;
    out.reserve(cloud->size());
    for (const pcl::PointXYZRGB& p : *cloud)
      out.push_back({p.x, p.y, p.z}, {p.r, p.g, p.b});
    return out;
  }

 private:
  std::string resolution_;
  Compression encoder_, decoder_;
};

}  // namespace

std::unique_ptr<CloudCodec> make_pcl_octree(const std::string& resolution) {
  return std::make_unique<PclOctreeCodec>(resolution);
}

}  // namespace ti::bench
