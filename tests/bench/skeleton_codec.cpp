// The project's skeleton codec in the codec benchmark: tiskelenc's tracker and encoder, and
// tiskeldec's decoder, behind the benchmark's interface (baselines/cloud_codec.h).
#include <memory>
#include <string>

#include "baselines/cloud_codec.h"
#include "codec/rate_control.h"
#include "codec/skel_codec.h"
#include "core/error.h"
#include "skeleton/tracker.h"

namespace ti::bench {
namespace {

core::PointCloud decode_frame(codec::SkelDecoder& decoder, std::span<const std::uint8_t> bytes) {
  codec::SkelDecodedFrame out;
  if (decoder.decode(bytes, out) != codec::SkelDecodeStatus::kDecoded)
    throw core::Error("skeleton codec: the decoder refused a frame");
  return std::move(out.cloud);
}

class SkeletonCodec : public CloudCodec {
 public:
  SkeletonCodec(const core::Skeleton& skeleton, const BenchFrame& warmup, int level)
      : level_(level), tracker_(skeleton) {
    // The key frame before the measured frames: they are all delta frames.
    tracker_.initialise(warmup.cloud, warmup.pose, warmup.t_s);
    codec::SkelEncoderOptions o;
    o.residual_level = level;
    encoder_ = std::make_unique<codec::SkelEncoder>(tracker_.skeleton(), o);
    std::vector<std::uint8_t> key;
    encoder_->encode(warmup.cloud, warmup.pose, true, key);
    key_bytes_ = key.size();
    codec::SkelDecodedFrame out;
    decoder_.decode(key, out);
  }
  std::string name() const override { return "skeleton"; }
  std::string setting() const override {
    return "level " + std::to_string(level_) + " % (key frame " + std::to_string(key_bytes_) +
           " B)";
  }
  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    const skeleton::TrackResult r = tracker_.track(frame.cloud, frame.t_s);
    std::vector<std::uint8_t> bytes;
    encoder_->encode(frame.cloud, r.pose, false, bytes);
    return bytes;
  }
  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    return decode_frame(decoder_, bytes);
  }

 private:
  int level_;
  skeleton::ArticulatedTracker tracker_;
  std::unique_ptr<codec::SkelEncoder> encoder_;
  codec::SkelDecoder decoder_;
  std::size_t key_bytes_ = 0;
};

class RateSkeletonCodec : public CloudCodec {
 public:
  RateSkeletonCodec(const core::Skeleton& skeleton, const BenchFrame& warmup, double kbps)
      : kbps_(kbps), tracker_(skeleton), rate_(options(kbps)) {
    tracker_.initialise(warmup.cloud, warmup.pose, warmup.t_s);
    encoder_ = std::make_unique<codec::SkelEncoder>(tracker_.skeleton());
  }
  std::string name() const override { return "skeleton, rate-controlled"; }
  std::string setting() const override { return std::to_string(int(kbps_)) + " kbit/s"; }
  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    const skeleton::TrackResult r = tracker_.track(frame.cloud, frame.t_s);
    std::vector<std::uint8_t> bytes;
    codec::SkelEncodeStats stats;
    codec::RateDecision d;
    codec::encode_at_rate(*encoder_, rate_, {}, frame.cloud, r.pose, frames_ % 150 == 0,
                          150 - frames_ % 150, bytes, stats, d);
    ++frames_;
    return bytes;
  }
  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    return decode_frame(decoder_, bytes);
  }

 private:
  static codec::RateControlOptions options(double kbps) {
    codec::RateControlOptions o;
    o.bitrate_kbps = kbps;
    o.fps = 15;
    return o;
  }
  double kbps_;
  skeleton::ArticulatedTracker tracker_;
  codec::RateController rate_;
  std::unique_ptr<codec::SkelEncoder> encoder_;
  codec::SkelDecoder decoder_;
  int frames_ = 0;
};

}  // namespace

std::unique_ptr<CloudCodec> make_skeleton_codec_at_rate(const core::Skeleton& skeleton,
                                                        const BenchFrame& warmup, double kbps) {
  return std::make_unique<RateSkeletonCodec>(skeleton, warmup, kbps);
}

std::unique_ptr<CloudCodec> make_skeleton_codec(const core::Skeleton& skeleton,
                                                const BenchFrame& warmup, int level) {
  return std::make_unique<SkeletonCodec>(skeleton, warmup, level);
}

}  // namespace ti::bench
