// The skeleton codec's encoder (skel_codec.h): a point cloud and the skeleton's pose in it to
// one key or delta frame. Thread-safety: one SkelEncoder per stream; not reentrant.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "image_coding.h"
#include "link_grid.h"
#include "skel_bitstream.h"
#include "skel_model.h"
#include "skeleton/segmentation.h"

namespace ti::codec {

struct LevelMap;  // skel_model_internal.h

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
  // Key frames: the model's grids from the assigned points; the model's radius codes and colours
  // (in scratch) and the cells observed; the frame, and the model's state as the decoder builds it.
  SkelModel model_grids() const;
  std::vector<std::uint8_t> model_images(const SkelModel& m);
  void write_key(SkelModel& m, std::vector<std::uint8_t>& out, SkelEncodeStats& stats);
  // Delta frames: the occupancy mask (and the state's occupancy moved); the residual maps at
  // `level` (in scratch) and their level map.
  void write_occupancy(ByteWriter& w, SkelModel& m, int occupancy_level, SkelEncodeStats& stats);
  const LevelMap& residual_images(const SkelModel& m, int level, int step_units);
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

}  // namespace ti::codec
