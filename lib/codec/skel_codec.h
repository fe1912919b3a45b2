// The skeleton codec: a point cloud of a performer as the motion of an articulated skeleton plus
// per-link residual maps (after Lien, Kurillo and Bajcsy). Bitstream: docs/bitstream.md; the
// grids and their atlas: link_grid.h; the frame header and pose coding: skel_bitstream.h.
//
// Key frame (self-contained): the skeleton (topology, rest geometry, radii), the pose, and the
// model: every link's points carried back to the rest pose (segmentation.h) and resampled on the
// link's cylindrical grid, each cell holding the mean radius (PNG, 16 bits, 0.1 mm, 0 = empty)
// and mean colour (JPEG) of its points.
//
// Both ends keep a state per cell (SkelModel): after a key frame the model, its empty cells
// predicted from their nearest filled neighbour (link_grid.h, fill_empty_cells), so newly seen
// surface costs residuals only.
//
// Delta frame: the pose, predicted from the frames before; and at residual level x > 0, the new
// cloud resampled on the same grids (after undoing each link's motion), minus the state, at x %
// of the cells: a coarse cell holds the mean radius residual (PNG, 8 bits, steps of depth_step,
// offset 128) and mean colour residual (JPEG, offset 128) of the fine cells it covers that hold
// new points, which both ends then add to the state; a mask (deflated bits) says which occupancy
// blocks changed from the last frame's. At level 0 a delta frame is the pose alone.
//
// The decoder's points are the cells shown, each placed at its centre angle and height at the
// state's radius, and moved by its link's motion (spread over upsample x upsample points).
//
// The encoder works closed-loop: it resamples each frame with the pose the decoder will rebuild
// (quantised) against the state the decoder holds (the decoded JPEG), so errors never accumulate.
//
// Thread-safety: one SkelEncoder / SkelDecoder per stream; not reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "image_coding.h"
#include "link_grid.h"
#include "skel_bitstream.h"
#include "skeleton/segmentation.h"

namespace ti::codec {

inline constexpr double kRadiusStep = 1e-4;  // metres per unit of a model radius

// What becomes of points that no link explains (farther outside every link's cylinder than the
// segmentation allows: loose clothes, hair, depth noise off the body, clutter).
enum class UnexplainedPoints : std::uint8_t {
  kNearestLink,  // coded on the link whose cylinder surface is nearest, when within nearest_reach_m
  kDrop,         // not coded
};

struct SkelEncoderOptions {
  int residual_level = 25;  // 0..100 % of the model grid's cells; 0: motion only
  int jpeg_quality = 25;    // colour residuals, 1..100
  // Key frames (docs/bitstream.md, "Key frame body"): the link grids' cells per point; the
  // model radius's step and the JPEG quality of its map, and of the colour map; and how many
  // 3 x 3 dilations and erosions close the holes between samples in the model's surface.
  double grid_density = 1.0;         // 0.25..4 (the original method: 2)
  double model_depth_step_mm = 1.0;  // 0.1..25.5
  int model_radius_quality = 75;     // 1..100
  int model_jpeg_quality = 50;       // 1..100
  int model_closing = 2;             // 0..4
  // Noisy input: the noise the encoder measures in a key frame (the spread of the radii within
  // a cell) is noise_threshold_mm or more. Then each frame's cell radii are smoothed over
  // `smoothing` cells around them (link_grid.h, smooth_cells), every cell's radius and colour
  // are filtered over time (the mean of its points since the key frame, the older points
  // forgotten once residual_memory points weigh in), and the radius residuals' step is at least
  // noisy_step times the noise.
  double noise_threshold_mm = 2.0;  // >= 0
  int smoothing = 3;                // 0..4 cells; 0: never
  double residual_memory = 8;       // 0..1000 points; 0: each frame's own
  double noisy_step = 0.5;          // 0..2
  double depth_step_mm = 4.0;       // step of the radius residuals, 0.1..25.5
  // Delta frames' poses: each link's rotation is quantised so that it moves the farthest point
  // of the body it carries by about this much (and the root position in steps of it).
  double pose_tolerance_mm = 0.5;  // 0.1..25.5
  // A radius residual is shrunk towards 0 by this many steps before rounding (0..4): changes
  // within the input's own noise cost nothing.
  double dead_zone = 1.0;
  // Occupancy blocks are the cells of the grid at min(occupancy_level, residual_level) %: at the
  // residuals' own cells up to level 25 (finer blocks cost a little and show the surface where
  // the frame has it: on seven motions from both inputs the best use of the bytes).
  int occupancy_level = 25;  // 1..100
  UnexplainedPoints unexplained = UnexplainedPoints::kNearestLink;
  double nearest_reach_m = 0.15;
  skeleton::SegmentationOptions segmentation;
  PngOptions png;
};

// Throws core::Error naming the option out of range.
void check_encoder_options(const SkelEncoderOptions& options);

struct SkelEncodeStats {
  bool key = false;
  std::uint32_t frame_number = 0;
  int residual_level = 0;
  std::size_t input_points = 0;
  std::size_t coded_points = 0;    // given to a link and resampled
  std::size_t dropped_points = 0;  // explained by no link (or not finite)
  std::size_t bytes = 0;           // the whole frame
  std::size_t pose_bytes = 0, occupancy_bytes = 0, depth_bytes = 0, colour_bytes = 0;
  std::size_t model_cells = 0;  // filled cells of the model
  double model_noise_mm = 0;    // key frames: the input's noise, as the encoder measured it
  double cpu_ms = 0;            // of the calling thread
  // Its parts: points to links and cylinder coordinates, resampling on the grids, coding.
  double assign_ms = 0, resample_ms = 0, code_ms = 0;
};

// The model both ends hold after a key frame (built identically from the key frame's bytes).
struct SkelModel {
  std::shared_ptr<const core::Skeleton> skeleton;
  std::uint32_t key_frame = 0;  // its frame number
  std::vector<LinkFrame> frames;
  std::vector<GridShape> shapes;
  AtlasLayout atlas;
  std::vector<std::uint16_t> radius_base;  // per link, kRadiusStep units: radius code 128
  std::vector<std::uint8_t> occupied;      // per atlas pixel: a cell of the model's surface
  std::size_t cells = 0;                   // of the model's surface
  // The running state (identical at both ends): the model after a key frame; each delta frame
  // with residuals adds them to every cell and says which cells are shown.
  std::vector<std::uint16_t> state_radius;  // per atlas pixel, kRadiusStep units (the key
                                            // frame's, empty cells included, at first)
  std::vector<std::uint8_t> state_colour;   // R, G and B planes of the atlas (the decoded key
                                            // frame's at first)
  std::vector<std::uint8_t> on;             // per atlas pixel: shown in the last frame
  int blocks_level = 0;                     // the last delta frame's occupancy level (0: none)
  std::vector<std::uint8_t> blocks;         // ... and its blocks, in link order
};

class SkelEncoder {
 public:
  // Throws core::Error for an invalid skeleton (or one of more than kMaxSkelLinks links) or
  // options.
  explicit SkelEncoder(const core::Skeleton& skeleton, const SkelEncoderOptions& options = {});
  ~SkelEncoder();
  SkelEncoder(const SkelEncoder&) = delete;
  SkelEncoder& operator=(const SkelEncoder&) = delete;

  const SkelEncoderOptions& options() const { return options_; }
  // Takes effect from the next frame (a new residual level needs no key frame).
  void set_options(const SkelEncoderOptions& options);

  // Codes `cloud`, in which the skeleton has `pose`, as one frame into `out`: a key frame when
  // `key` is set, for the first frame, and when a frame would need a link the model lacks;
  // otherwise a delta frame. Throws core::Error when the pose does not fit the skeleton or is
  // not finite.
  void encode(const core::PointCloud& cloud, const core::Pose& pose, bool key,
              std::vector<std::uint8_t>& out, SkelEncodeStats* stats = nullptr);

  // The number the next frame gets (frames count from 0 by default); for an encoder that starts
  // after input frames it did not code (waiting for the performer's calibration pose), so that
  // frame numbers still count the input's frames.
  void set_next_frame_number(std::uint32_t n) { next_frame_ = n; }

  const core::Skeleton& skeleton() const { return *skeleton_; }
  bool has_model() const { return model_.has_value(); }
  const SkelModel& model() const { return *model_; }

 private:
  struct Scratch;
  void assign(const core::PointCloud& cloud, const std::vector<Eigen::Isometry3d>& transforms,
              SkelEncodeStats& stats);
  void accumulate(const core::PointCloud& cloud, const SkelModel& model);
  void encode_key(const core::PointCloud& cloud, std::vector<std::uint8_t>& out,
                  SkelEncodeStats& stats);
  void encode_delta(std::vector<std::uint8_t>& out, SkelEncodeStats& stats);
  float measure_noise(const SkelModel& m) const;  // metres
  void filter_cells(const AtlasLayout& atlas, bool key);
  bool noisy() const;

  SkelEncoderOptions options_;
  std::shared_ptr<const core::Skeleton> skeleton_;  // coordinates rounded to float32
  std::optional<SkelModel> model_;
  std::uint32_t next_frame_ = 0;
  QuantisedPose pose_;  // of the last key frame
  PoseCoder poses_;
  JpegCoder jpeg_;
  float noise_m_ = 0;  // the last key frame's input noise
  std::unique_ptr<Scratch> scratch_;
};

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
  void reconstruct(const std::vector<Eigen::Isometry3d>& transforms, core::PointCloud& cloud,
                   double& cpu_ms);

  SkelDecoderOptions options_;
  std::optional<SkelModel> model_;
  bool chain_ok_ = false;  // the next delta frame may follow
  std::uint32_t last_frame_ = 0;
  PoseCoder poses_;
  JpegCoder jpeg_;
  std::unique_ptr<Scratch> scratch_;
};

// The raw size of a cloud as the design counts it: 15 bytes per point (float32 x, y, z and
// uint8 r, g, b).
inline std::size_t raw_cloud_bytes(std::size_t points) {
  return 15 * points;
}

}  // namespace ti::codec
