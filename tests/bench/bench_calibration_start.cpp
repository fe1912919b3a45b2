// Starting without a known pose (lib/skeleton/calibration_start.h): the skeleton and first pose
// measured from the performer standing in a T-pose or an A-pose, against the studio's truth.
// Run from the project root:
//   build/tests/bench_calibration_start [--stereo] [--track]
// For each body (procedural, MakeHuman) and calibration pose, and each input (body samples,
// the 12 clusters' fused true depth, with --stereo also their fused titrinocular depth), at
// t = 0.5 s of the lead-in (the performer holds the pose 1.5 s) and turned to four headings:
// whether the fit is confident, the heading error, the mean and worst joint error and the worst
// link length error (every link, by name, against the performer's).
//
// With --track, it then tracks 150 frames (10 s at 15 frames/s: the rest of the hold, the move
// into the tai-chi form, 7.5 s of it) from the fitted start and, for comparison, from the true
// skeleton and first pose, on body samples and on fused true depth, heading 0.
//
// Targets (issue): first pose within 30 mm mean joint error, link lengths within 5 %; tracking
// afterwards as good as from the true first pose.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "common/shared_data.h"
#include "common/tracking_run.h"
#include "common/tracking_sources.h"
#include "skeleton/calibration_start.h"
#include "stereo/trinocular.h"
#include "studio/calibration_pose.h"
#include "studio/studio_rig.h"
#include "studio/surface_samples.h"

namespace {

using ti::studio::CalibrationPose;

// A performance turned about the vertical through the origin: a performer faces any way.
class TurnedMotion : public ti::studio::Motion {
 public:
  TurnedMotion(std::shared_ptr<const ti::studio::Motion> m, double deg)
      : m_(std::move(m)),
        turn_(Eigen::AngleAxisd(deg * std::numbers::pi / 180, Eigen::Vector3d::UnitY())) {}
  ti::core::Pose pose_at(double t) const override {
    ti::core::Pose p = m_->pose_at(t);
    p.local_rotations[0] = turn_ * p.local_rotations[0];
    p.root_position_m = turn_ * p.root_position_m;
    return p;
  }
  std::optional<double> duration_s() const override { return m_->duration_s(); }

 private:
  std::shared_ptr<const ti::studio::Motion> m_;
  Eigen::Quaterniond turn_;
};

// The 12 clusters' true depth (or titrinocular depth) at t, fused as tifuse does.
ti::core::PointCloud fused(const ti::studio::StudioSettings& base,
                           const ti::studio::Performance& performance, double t, bool stereo) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  ti::fusion::Fuser fuser(ti::test::studio_fusion_settings());
  std::vector<ti::core::RgbdFrame> frames;
  std::vector<std::unique_ptr<ti::fusion::BackProjection>> projections;
  std::vector<ti::fusion::ClusterView> views;
  for (const auto& c : rig.clusters) {
    ti::studio::StudioSettings s = base;
    s.cluster = c.id;
    ti::studio::Studio studio(s, rig, performance);
    if (stereo) {
      ti::stereo::TrinocularDepth depth(c);
      ti::core::RgbdFrame out;
      std::uint64_t key = 1;
      for (int i = 0; i < 10; ++i) {
        const auto im = studio.render_empty(i / 15.0, key++).images;
        depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
      }
      const auto im = studio.render(t, key, ti::studio::StudioOutput::kCluster).images;
      depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
      frames.push_back(out);
    } else {
      frames.push_back(studio.render(t, 1, ti::studio::StudioOutput::kRgbd).truth);
    }
    projections.push_back(
        std::make_unique<ti::fusion::BackProjection>(c.camera(ti::core::CameraRole::kReference)));
  }
  for (std::size_t i = 0; i < frames.size(); ++i)
    views.push_back({projections[i].get(), &frames[i], std::uint8_t(rig.clusters[i].id)});
  ti::core::PointCloud cloud;
  fuser.fuse(views, cloud);
  return cloud;
}

struct Row {
  bool confident = false;
  std::string reason;
  double heading_err_deg = 0, joint_mean_mm = 0, joint_max_mm = 0, length_max_pct = 0;
  std::string worst_link;
};

Row compare(const ti::skeleton::CalibrationStart& fit, const ti::core::Skeleton& truth_skeleton,
            const ti::core::Pose& truth_pose, double truth_heading_deg) {
  Row r;
  r.confident = fit.confident;
  r.reason = fit.reason;
  if (!fit.confident)
    return r;
  double d = std::fmod(fit.heading_deg - truth_heading_deg + 540.0, 360.0) - 180.0;
  r.heading_err_deg = std::abs(d);
  const auto tt = ti::core::forward_kinematics(truth_skeleton, truth_pose);
  const auto tf = ti::core::forward_kinematics(fit.skeleton, fit.pose);
  const auto jt = ti::core::joint_positions(truth_skeleton, tt);
  const auto jf = ti::core::joint_positions(fit.skeleton, tf);
  double sum = 0;
  int n = 0;
  for (int l = 0; l < fit.skeleton.size(); ++l) {
    const int t = truth_skeleton.find(fit.skeleton.links[l].name);
    if (t < 0)
      continue;
    const double e = 1000 * (jf[l] - jt[t]).norm();
    sum += e;
    ++n;
    r.joint_max_mm = std::max(r.joint_max_mm, e);
    const double lt = truth_skeleton.links[t].length_m(), lf = fit.skeleton.links[l].length_m();
    const double pct = 100 * std::abs(lf - lt) / lt;
    if (std::getenv("TI_VERBOSE"))
      std::printf("    %-12s joint %6.1f mm  length %5.0f / %5.0f mm (%+5.1f %%)\n",
                  fit.skeleton.links[l].name.c_str(), e, 1000 * lf, 1000 * lt,
                  100 * (lf - lt) / lt);
    if (pct > r.length_max_pct) {
      r.length_max_pct = pct;
      r.worst_link = fit.skeleton.links[l].name;
    }
  }
  r.joint_mean_mm = n ? sum / n : 0;
  return r;
}

}  // namespace

void track_from_start(const std::string& body, CalibrationPose pose) {
  ti::studio::StudioSettings settings;
  settings.body = body;
  settings.start_pose = pose;
  auto performer = ti::test::make_performer(settings);
  ti::test::StudioViews views(settings);
  const std::string body_name = body == "procedural" ? "procedural" : "makehuman";
  const char* pose_name = pose == CalibrationPose::kT ? "t-pose" : "a-pose";
  for (int input = 0; input < 2; ++input) {
    const ti::test::FrameSource source =
        input == 0 ? ti::test::body_source(*performer, 75000) : ti::test::fused_truth_source(views);
    const double t0 = 0.5;
    const ti::skeleton::CalibrationStart fit =
        ti::skeleton::fit_calibration_pose(source(0, t0).cloud);
    if (!fit.confident) {
      std::printf("%s %s: no start: %s\n", body_name.c_str(), pose_name, fit.reason.c_str());
      continue;
    }
    for (int from_truth = 1; from_truth >= 0; --from_truth) {
      ti::skeleton::ArticulatedTracker tracker(from_truth ? performer->skeleton() : fit.skeleton);
      const ti::test::TrackingSummary s = ti::test::run_tracking(
          tracker, source, 150, 15, t0, {}, {}, from_truth ? nullptr : &fit.pose);
      ti::test::print_summary(body_name + " " + pose_name + (input ? " fused" : " samples") +
                                  (from_truth ? ", true start" : ", fitted start"),
                              s);
    }
  }
}

int main(int argc, char** argv) {
  bool stereo = false, track = false;
  for (int i = 1; i < argc; ++i) {
    stereo = stereo || std::strcmp(argv[i], "--stereo") == 0;
    track = track || std::strcmp(argv[i], "--track") == 0;
  }
  std::vector<std::string> bodies = {"procedural"};
  const auto mh = ti::test::shared_data("body/makehuman");
  if (std::filesystem::is_directory(mh))
    bodies.push_back(mh.string());
  else
    std::printf("(no %s: the MakeHuman body is left out)\n", mh.c_str());
  std::printf("%-10s %-7s %-7s %4s %9s %8s %8s %8s  %s\n", "body", "pose", "input", "deg",
              "heading", "mean mm", "max mm", "len %", "worst link / reason");
  for (const std::string& body : bodies) {
    const std::string body_name = body == "procedural" ? "procedural" : "makehuman";
    for (CalibrationPose pose : {CalibrationPose::kT, CalibrationPose::kA}) {
      for (double heading : {0.0, 100.0, 200.0, 290.0}) {
        ti::studio::StudioSettings settings;
        settings.body = body;
        settings.start_pose = pose;
        const ti::studio::SharedBody shared = ti::studio::shared_body(body);
        ti::studio::Performance performance =
            ti::studio::make_performance(settings, *shared.skeleton);
        performance.motion = std::make_shared<TurnedMotion>(performance.motion, heading);
        const ti::studio::Performer performer(*shared.skeleton, shared.body, performance.motion);
        const double t = 0.5;
        const ti::studio::PosedBody posed = performer.pose(t);
        const Eigen::Vector3d fwd = posed.pose.local_rotations[0] * Eigen::Vector3d::UnitZ();
        const double truth_heading = std::atan2(fwd.x(), fwd.z()) * 180 / std::numbers::pi;
        const char* pose_name = pose == CalibrationPose::kT ? "t-pose" : "a-pose";
        std::vector<std::pair<const char*, ti::core::PointCloud>> inputs;
        inputs.emplace_back("samples",
                            ti::studio::sample_surface(performer.body(), posed, 75000, 7));
        inputs.emplace_back("fused", fused(settings, performance, t, false));
        if (stereo)
          inputs.emplace_back("stereo", fused(settings, performance, t, true));
        for (const auto& [input, cloud] : inputs) {
          const Row r = compare(ti::skeleton::fit_calibration_pose(cloud), performer.skeleton(),
                                posed.pose, truth_heading);
          std::printf("%-10s %-7s %-7s %4.0f %9.1f %8.1f %8.1f %8.1f  %s\n", body_name.c_str(),
                      pose_name, input, heading, r.heading_err_deg, r.joint_mean_mm, r.joint_max_mm,
                      r.length_max_pct, r.confident ? r.worst_link.c_str() : r.reason.c_str());
          std::fflush(stdout);
        }
      }
    }
  }
  if (track)
    for (const std::string& body : bodies)
      for (CalibrationPose pose : {CalibrationPose::kT, CalibrationPose::kA})
        track_from_start(body, pose);
  return 0;
}
