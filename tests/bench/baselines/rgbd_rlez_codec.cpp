// The original system's cluster link as a baseline (cloud_codec.h): each cluster's maps through
// lib/codec's RLE + zlib, then the receiver's fusion.
#include <cstring>
#include <stdexcept>

#include "cloud_codec.h"
#include "codec/rgbd_rlez.h"

namespace ti::bench {
namespace {

class RgbdRlezCodec : public CloudCodec {
 public:
  RgbdRlezCodec(std::vector<const fusion::BackProjection*> projections,
                std::vector<std::uint8_t> ids, fusion::FusionSettings settings, int level)
      : receiver_(std::move(projections), std::move(ids), settings), level_(level) {}
  std::string name() const override { return "RLE + zlib (cluster link)"; }
  std::string setting() const override { return "zlib level " + std::to_string(level_); }

  // The clusters' payloads one after the other, each after its 4-byte length.
  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    codec::RgbdRlezOptions o;
    o.level = level_;
    std::vector<std::uint8_t> out;
    for (const core::RgbdFrame& f : frame.clusters) {
      const std::vector<std::uint8_t> p = codec::encode_rgbd_rlez(f, o);
      const std::uint32_t n = std::uint32_t(p.size());
      const auto* len = reinterpret_cast<const std::uint8_t*>(&n);
      out.insert(out.end(), len, len + 4);
      out.insert(out.end(), p.begin(), p.end());
    }
    return out;
  }

  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    std::vector<core::RgbdFrame> frames;
    std::size_t at = 0;
    for (const fusion::BackProjection* projection : receiver_.projections()) {
      std::uint32_t n = 0;
      if (at + 4 > bytes.size())
        throw std::runtime_error("cluster link: truncated");
      std::memcpy(&n, bytes.data() + at, 4);
      at += 4;
      if (at + n > bytes.size())
        throw std::runtime_error("cluster link: truncated");
      const core::Camera& cam = projection->camera();
      frames.push_back(codec::decode_rgbd_rlez(bytes.subspan(at, n), cam.width, cam.height));
      at += n;
    }
    return receiver_.fuse(frames);
  }

 private:
  ReceiverFusion receiver_;
  int level_;
};

}  // namespace

std::unique_ptr<CloudCodec> make_rgbd_rlez(std::vector<const fusion::BackProjection*> projections,
                                           std::vector<std::uint8_t> cluster_ids,
                                           fusion::FusionSettings settings, int level) {
  return std::make_unique<RgbdRlezCodec>(std::move(projections), std::move(cluster_ids),
                                         std::move(settings), level);
}

}  // namespace ti::bench
