// The synthetic studio as one object: the performer (body + motion) seen by one cluster of the
// virtual rig, rendered at any time. This is what the tistudiosrc element wraps.
//
// A frame at time t depends only on (settings, rig, t, frame key): every instance with the same
// settings renders the same pose for the same t, and the same bytes for the same frame key.
//
// Thread-safety: construction is expensive (builds the body mesh and ray-traces the room);
// render() is not reentrant on one instance (scratch buffers); separate instances are
// independent.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "board_motion.h"
#include "body.h"
#include "bvh_motion.h"
#include "calibration_pose.h"
#include "cluster_renderer.h"
#include "core/rgbd_frame.h"
#include "core/rig.h"
#include "frame_clock.h"
#include "io/bvh.h"
#include "makehuman.h"
#include "performer.h"
#include "studio_rig.h"

namespace ti::studio {

struct StudioSettings {
  int cluster = 0;
  std::string motion_path;  // empty: the procedural tai-chi form; else a BVH file
  io::BvhUnit bvh_unit = io::BvhUnit::kAuto;
  // "procedural" (11 mm mesh), "procedural-fine" (6 mm), or a MakeHuman asset directory
  // (makehuman.h), e.g. ../shared/data/body/makehuman.
  std::string body = "procedural";
  std::uint64_t seed = 0;
  NoiseOptions noise;
  // The performer first holds this pose (1.5 s), then moves into the motion (1 s), as a
  // performer does for a tracker that starts without a known pose (calibration_pose.h).
  CalibrationPose start_pose = CalibrationPose::kNone;
};

enum class StudioOutput { kCluster, kRgbd, kColour };

struct StudioFrame {
  PosedBody posed;        // the true pose (and posed mesh)
  LitBody lit;            // render(): the posed mesh's colours under the studio's lights
  ClusterImages images;   // kCluster (with true depth) and kColour (colour only is used)
  core::RgbdFrame truth;  // kRgbd
};

// The images of `frame` that form `output`'s stream, in order: kCluster the reference, second and
// third grey images and the colour; kRgbd the true depth (millimetres) and colour; kColour the
// colour. They point into `frame`.
std::vector<const cv::Mat*> output_planes(const StudioFrame& frame, StudioOutput output);

// The rig from `path` when the file exists, otherwise nullopt. Throws core::Error for a file
// that exists but is broken.
std::optional<core::Rig> load_rig_if_present(const std::filesystem::path& path);

// The body and its skeleton for StudioSettings::body, built once per process and value and
// shared (thread-safe). Throws core::Error for an unknown value or a broken MakeHuman directory.
struct SharedBody {
  std::shared_ptr<const core::Skeleton> skeleton;
  std::shared_ptr<const BodyMesh> body;
};
SharedBody shared_body(const std::string& body);

// Writes `rig` to `path` atomically (a temporary file renamed over it), so that several sources
// that start together and all write the same rig never leave a partial file.
void write_rig_atomically(const core::Rig& rig, const std::filesystem::path& path);

// The motion of StudioSettings (the tai-chi form, or the BVH file retargeted onto `skeleton`)
// and a description of it, e.g. "walk.bvh: 994 frames at 120 fps, naming scheme cmu-cgspeed,
// unit cmu". Throws core::Error for a broken or unusable motion file.
struct Performance {
  std::shared_ptr<const Motion> motion;
  std::string description;
};
Performance make_performance(const StudioSettings& settings, const core::Skeleton& skeleton);

class Studio {
 public:
  // Throws core::Error when the cluster is not in the rig, the motion file is broken, etc.
  // `performance`, when given, must have been made for these settings' body (it saves parsing
  // the motion file again).
  Studio(const StudioSettings& settings, const core::Rig& rig, Performance performance = {});

  const core::Cluster& cluster() const { return renderer_->cluster(); }
  const Performer& performer() const { return *performer_; }
  // Length of the performance; nullopt for the endless procedural form.
  std::optional<double> duration_s() const { return performer_->motion().duration_s(); }
  // Describes the motion (see Performance).
  const std::string& motion_description() const { return motion_description_; }

  // `with_true_depth` (kCluster only): also the reference camera's true depth in
  // images.true_depth_mm.
  StudioFrame render(double t_s, std::uint64_t frame_key, StudioOutput output,
                     bool with_true_depth = false);
  // The cluster's cameras at time `t_s` with nobody in the studio (a background plate; only
  // `images` is filled, true depth all 0 when asked for).
  StudioFrame render_empty(double t_s, std::uint64_t frame_key, bool with_true_depth = false);
  // Ground truth of the empty studio (only `truth` is filled: no depth, the noise-free room).
  StudioFrame render_empty_truth(double t_s);
  // The cluster's cameras at time `t_s` with a calibration board carried through the studio
  // (board_motion.h) instead of the performer; only `images` is filled.
  StudioFrame render_board(double t_s, std::uint64_t frame_key, const core::ChessBoard& board,
                           const BoardMotionOptions& motion = {}, bool with_true_depth = false);
  // The frame a studio source (tistudiosrc) sends for `output` at `time`: before the performance
  // the empty studio (its ground truth for kRgbd); then, at the performance's time, `board` when
  // given (not for kRgbd: the board has no ground truth), else the performer.
  StudioFrame render_output(StudioOutput output, const SourceTime& time, std::uint64_t frame_key,
                            const core::ChessBoard* board = nullptr);

 private:
  std::shared_ptr<const Performer> performer_;
  std::unique_ptr<ClusterRenderer> renderer_;
  std::string motion_description_;
};

}  // namespace ti::studio
