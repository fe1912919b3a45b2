// The skeleton codec's decoder (skel_codec.h): one frame's bytes to the skeleton's pose and the
// decoded cloud. Thread-safety: one SkelDecoder per stream; not reentrant.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "byte_io.h"
#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "image_coding.h"
#include "skel_bitstream.h"
#include "skel_model.h"

namespace ti::codec {

enum class SkelDecodeStatus : std::uint8_t {
  kDecoded,
  kNeedKeyFrame,  // a delta frame without the frames it depends on: dropped
  kConfig,        // a config frame: the stream's skeleton (out.skeleton), no cloud
};

struct SkelDecodedFrame {
  bool key = false;
  std::uint32_t frame_number = 0;
  int residual_level = 0;
  std::shared_ptr<const core::Skeleton> skeleton;
  core::Pose pose;
  std::vector<Eigen::Isometry3d> link_transforms;  // rest -> posed
  core::PointCloud cloud;
  // CPU time of the calling thread: the whole frame, and its parts (reading the bytes with the
  // images in them, moving the running state, building the points).
  double cpu_ms = 0, read_ms = 0, state_ms = 0, reconstruct_ms = 0;
};

struct SkelDecoderOptions {
  // Points per cell side: each filled cell becomes upsample x upsample points, spread over the
  // cell, their radius and colour interpolated (bilinearly) from the neighbouring filled cells
  // whose radius is within blend_limit_m of this one's (a cell across a fold or an edge keeps
  // its own). 1: one point per cell, at its centre.
  int upsample = 2;  // 1..4
  double blend_limit_m = 0.02;
};

class SkelDecoder {
 public:
  // Throws core::Error for options out of range.
  explicit SkelDecoder(const SkelDecoderOptions& options = {});
  const SkelDecoderOptions& options() const { return options_; }
  void set_options(const SkelDecoderOptions& options);
  ~SkelDecoder();
  SkelDecoder(const SkelDecoder&) = delete;
  SkelDecoder& operator=(const SkelDecoder&) = delete;

  // Decodes one frame into `out`. A delta frame that does not follow the last decoded frame of
  // the same key frame (lost or refused frames between, or no key frame yet) returns
  // kNeedKeyFrame and changes nothing. A malformed frame (truncated, corrupt, inconsistent)
  // throws core::Error naming the problem; the decoder then needs a key frame (a lost delta
  // breaks the chain of poses), unless the frame was a key frame whose bytes could not even be
  // checked, in which case the old model stays.
  SkelDecodeStatus decode(std::span<const std::uint8_t> frame, SkelDecodedFrame& out);

  bool has_model() const { return model_.has_value(); }
  const SkelModel& model() const { return *model_; }
  // Forgets the model (a new stream).
  void reset();

 private:
  struct Scratch;
  void decode_key(ByteReader& r, std::uint32_t frame_number, SkelDecodedFrame& out);
  void decode_delta(ByteReader& r, std::uint32_t frame_number, SkelDecodedFrame& out);

  SkelDecoderOptions options_;
  std::optional<SkelModel> model_;
  bool chain_ok_ = false;  // the next delta frame may follow
  std::uint32_t last_frame_ = 0;
  PoseCoder poses_;
  JpegCoder jpeg_;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace ti::codec
