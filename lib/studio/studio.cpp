#include "studio.h"

#include <unistd.h>
#include <cstdio>
#include <map>
#include <mutex>
#include <system_error>

#include "core/error.h"
#include "io/rig_file.h"
#include "performer_skeleton.h"
#include "tai_chi.h"

namespace ti::studio {

std::optional<core::Rig> load_rig_if_present(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return std::nullopt;
  return io::load_rig(path);
}

SharedBody shared_body(const std::string& body) {
  if (body == "procedural" || body.empty())
    return {std::make_shared<const core::Skeleton>(performer_skeleton()),
            shared_performer_body({.voxel_m = 0.011})};
  if (body == "procedural-fine")
    return {std::make_shared<const core::Skeleton>(performer_skeleton()),
            shared_performer_body({.voxel_m = 0.006})};
  static std::mutex mutex;
  static std::map<std::string, SharedBody> cache;  // few distinct values per process
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(body);
  if (it != cache.end())
    return it->second;
  std::error_code ec;
  if (!std::filesystem::is_directory(body, ec))
    throw core::Error("body '" + body +
                      "': not 'procedural', 'procedural-fine' or a MakeHuman directory");
  LoadedBody loaded = load_makehuman(body);
  SharedBody shared{std::make_shared<const core::Skeleton>(std::move(loaded.skeleton)),
                    std::make_shared<const BodyMesh>(std::move(loaded.body))};
  cache[body] = shared;
  return shared;
}

void write_rig_atomically(const core::Rig& rig, const std::filesystem::path& path) {
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" +
         std::to_string(reinterpret_cast<std::uintptr_t>(&rig));
  io::save_rig(rig, tmp);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw core::Error(path.string() + ": cannot write the rig file: " + ec.message());
  }
}

Performance make_performance(const StudioSettings& settings, const core::Skeleton& skeleton) {
  Performance p;
  if (settings.motion_path.empty()) {
    p.motion = std::make_shared<TaiChiMotion>(skeleton);
    p.description = "procedural tai-chi form";
  } else {
    BvhOptions options;
    options.unit = settings.bvh_unit;
    auto bvh = std::make_shared<BvhMotion>(io::load_bvh(settings.motion_path), skeleton, options);
    char buf[256];
    char scaled[64] = "";
    if (bvh->path_scale() < 1)
      std::snprintf(scaled, sizeof scaled, ", walk shortened to %.0f %% to stay in the workspace",
                    100 * bvh->path_scale());
    std::snprintf(buf, sizeof buf, ": %d frames at %.4g fps, naming scheme %s, unit %s%s%s",
                  bvh->clip().frame_count, 1.0 / bvh->clip().frame_time_s, bvh->scheme().c_str(),
                  std::string(io::unit_name(bvh->unit())).c_str(),
                  bvh->skipped_t_pose() ? ", T-pose frame 0 skipped" : "", scaled);
    p.description = settings.motion_path + buf;
    p.motion = bvh;
  }
  if (settings.start_pose != CalibrationPose::kNone) {
    auto lead = std::make_shared<CalibrationLeadIn>(skeleton, settings.start_pose, p.motion);
    p.description += ", after " + std::string(calibration_pose_name(settings.start_pose)) +
                     " for " + std::to_string(int(lead->lead_s() * 10) / 10.0).substr(0, 3) + " s";
    p.motion = lead;
  }
  return p;
}

Studio::Studio(const StudioSettings& settings, const core::Rig& rig, Performance performance) {
  const core::Cluster* cluster = rig.find(settings.cluster);
  if (!cluster) {
    std::string ids;
    for (const core::Cluster& c : rig.clusters)
      ids += (ids.empty() ? "" : ", ") + std::to_string(c.id);
    throw core::Error("cluster " + std::to_string(settings.cluster) +
                      " is not in the rig (clusters: " + ids + ")");
  }
  const SharedBody body = shared_body(settings.body);
  const core::Skeleton& skeleton = *body.skeleton;
  if (!performance.motion)
    performance = make_performance(settings, skeleton);
  const std::shared_ptr<const Motion> motion = performance.motion;
  motion_description_ = performance.description;
  performer_ = std::make_shared<const Performer>(skeleton, body.body, motion);
  renderer_ = std::make_unique<ClusterRenderer>(*cluster, Lighting::studio(), settings.seed,
                                                settings.noise);
}

StudioFrame Studio::render(double t_s, std::uint64_t frame_key, StudioOutput output,
                           bool with_true_depth) {
  StudioFrame f;
  f.posed = performer_->pose(t_s);
  f.lit = light_body(performer_->body(), f.posed, Lighting::studio());
  if (output == StudioOutput::kRgbd)
    f.truth = renderer_->render_truth(performer_->body(), f.posed, f.lit);
  else
    f.images = renderer_->render(performer_->body(), f.posed, f.lit, frame_key,
                                 with_true_depth && output == StudioOutput::kCluster,
                                 output == StudioOutput::kColour);
  return f;
}

StudioFrame Studio::render_empty(double t_s, std::uint64_t frame_key, bool with_true_depth) {
  StudioFrame f;
  f.posed.t_s = t_s;
  f.images = renderer_->render_empty(t_s, frame_key, with_true_depth);
  return f;
}

StudioFrame Studio::render_empty_truth(double t_s) {
  StudioFrame f;
  f.posed.t_s = t_s;
  f.truth = renderer_->render_truth_empty(t_s);
  return f;
}

StudioFrame Studio::render_board(double t_s, std::uint64_t frame_key, const core::ChessBoard& board,
                                 const BoardMotionOptions& motion, bool with_true_depth) {
  StudioFrame f;
  f.posed.t_s = t_s;
  const BoardPlacement place = board_placement(t_s, board, motion);
  f.images = renderer_->render_board(board, place.board_to_world, t_s, frame_key, with_true_depth);
  return f;
}

StudioFrame Studio::render_output(StudioOutput output, const SourceTime& time,
                                  std::uint64_t frame_key, const core::ChessBoard* board) {
  if (time.empty)
    return output == StudioOutput::kRgbd ? render_empty_truth(time.t_s)
                                         : render_empty(time.t_s, frame_key);
  if (!board)
    return render(time.performance_s, frame_key, output);
  if (output == StudioOutput::kRgbd)
    throw core::Error("a board capture has no ground-truth output");
  return render_board(time.performance_s, frame_key, *board);
}

std::vector<const cv::Mat*> output_planes(const StudioFrame& frame, StudioOutput output) {
  switch (output) {
    case StudioOutput::kCluster:
      return {&frame.images.gray[0], &frame.images.gray[1], &frame.images.gray[2],
              &frame.images.colour};
    case StudioOutput::kRgbd:
      return {&frame.truth.depth_mm, &frame.truth.colour};
    case StudioOutput::kColour:
      return {&frame.images.colour};
  }
  return {};
}

}  // namespace ti::studio
