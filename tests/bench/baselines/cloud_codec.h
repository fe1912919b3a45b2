// The codecs the codec benchmark puts side by side (tests/bench/bench_codecs.cpp), behind one
// interface: a frame in (the fused cloud and the clusters' depth + colour maps it was fused
// from), bytes out, and back to a cloud. Each is the real library: the project's cluster link
// (RLE + zlib, then fusion at the receiver), Google Draco, PCL's octree compression, H.264.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/rgbd_frame.h"
#include "core/skeleton.h"
#include "fusion/fusion.h"

namespace ti::bench {

struct BenchFrame {
  std::vector<core::RgbdFrame> clusters;  // one per cluster, the fused cloud's input
  core::PointCloud cloud;                 // fused with the benchmark's fusion settings
  double t_s = 0;                         // performance time
  core::Pose pose;                        // the performer's true pose
};

class CloudCodec {
 public:
  virtual ~CloudCodec() = default;
  virtual std::string name() const = 0;
  virtual std::string setting() const = 0;
  // Frames come in order; a codec may predict from earlier ones (its decoder then sees the same
  // order).
  virtual std::vector<std::uint8_t> encode(const BenchFrame& frame) = 0;
  virtual core::PointCloud decode(std::span<const std::uint8_t> bytes) = 0;
};

// The receiving end of the codecs that send the clusters' maps: fuses decoded maps as the
// reference was fused. The projections must outlive it.
class ReceiverFusion {
 public:
  ReceiverFusion(std::vector<const fusion::BackProjection*> projections,
                 std::vector<std::uint8_t> cluster_ids, fusion::FusionSettings settings)
      : projections_(std::move(projections)), ids_(std::move(cluster_ids)), fuser_(settings) {
    if (ids_.size() != projections_.size())
      throw std::invalid_argument("receiver fusion: one cluster id per projection");
  }
  const std::vector<const fusion::BackProjection*>& projections() const { return projections_; }
  core::PointCloud fuse(const std::vector<core::RgbdFrame>& frames) {
    std::vector<fusion::ClusterView> views;
    for (std::size_t c = 0; c < frames.size() && c < projections_.size(); ++c)
      views.push_back({projections_[c], &frames[c], ids_[c]});
    core::PointCloud out;
    fuser_.fuse(views, out);
    return out;
  }

 private:
  std::vector<const fusion::BackProjection*> projections_;
  std::vector<std::uint8_t> ids_;
  fusion::Fuser fuser_;
};

// Google Draco's point cloud coding, positions quantised to `position_bits`, colour as 8-bit.
std::unique_ptr<CloudCodec> make_draco(int position_bits, int speed = 5);

// PCL's octree point cloud compression with one of its profiles: "low", "med" or "high"
// resolution, online (with colour).
std::unique_ptr<CloudCodec> make_pcl_octree(const std::string& resolution);

// The original system's cluster link: every cluster's depth and colour maps coded losslessly
// with runs and zlib (lib/codec/rgbd_rlez.h), fused again after decoding. `projections` and
// `settings` are the receiver's (the same as the reference's fusion); the pointers must outlive
// the codec.
std::unique_ptr<CloudCodec> make_rgbd_rlez(std::vector<const fusion::BackProjection*> projections,
                                           std::vector<std::uint8_t> cluster_ids,
                                           fusion::FusionSettings settings, int level = 1);

// H.264 (GStreamer's x264enc and avdec_h264) on the clusters' colour and depth maps, tiled into
// two 1280x720 videos at a constant quantiser, depth as 8- or 10-bit inverse depth
// (h264_codec.cpp says how); fused again after decoding. Needs gst_init().
std::unique_ptr<CloudCodec> make_h264(std::vector<const fusion::BackProjection*> projections,
                                      std::vector<std::uint8_t> cluster_ids,
                                      fusion::FusionSettings settings, int quantiser,
                                      int depth_bits);

// The same at constant bitrates (x264's CBR), colour and depth each their own, 10-bit depth by
// default; named by the share of the rate on depth.
std::unique_ptr<CloudCodec> make_h264_at_rate(
    std::vector<const fusion::BackProjection*> projections, std::vector<std::uint8_t> cluster_ids,
    fusion::FusionSettings settings, int colour_kbps, int depth_kbps, int depth_bits = 10);

// The project's skeleton codec (tests/bench/skeleton_codec.cpp) at residual level `level`: the
// tracker starts from `warmup`'s true pose and the encoder sends it as the key frame, so every
// measured frame is a delta frame (setting() says the key frame's size).
std::unique_ptr<CloudCodec> make_skeleton_codec(const core::Skeleton& skeleton,
                                                const BenchFrame& warmup, int level);

// The skeleton codec holding `kbps` (codec/rate_control.h) at 15 frames/s: the tracker starts
// from `warmup`'s true pose, and the first measured frame is the stream's key frame (a key frame
// every 150 frames after it).
std::unique_ptr<CloudCodec> make_skeleton_codec_at_rate(const core::Skeleton& skeleton,
                                                        const BenchFrame& warmup, double kbps);

}  // namespace ti::bench
