// Runs the articulated tracker over a studio performance and measures it against the true pose:
// the error of every joint in every frame, the frames lost, whether the objective ever rose, and
// the CPU time per stage. Shared by the tracking tests and the tracking benchmark.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "metrics/surface_distance.h"
#include "skeleton/tracker.h"
#include "studio/performer.h"

namespace ti::test {

// A frame of a sequence: the cloud to track and the true pose at its time.
struct TrackingFrame {
  core::PointCloud cloud;
  studio::PosedBody truth;
};
using FrameSource = std::function<TrackingFrame(int frame, double t_s)>;

// A frame whose mean joint error exceeds this is off track (the goal's 95th percentile).
inline constexpr double kOffTrack_m = 0.06;

struct TrackingSummary {
  int frames = 0;
  int lost = 0, recovered = 0;
  std::vector<double> joint_errors_m;  // every joint of every tracked frame
  std::vector<double> frame_errors_m;  // per frame: mean over its joints
  double mean_m = 0, p95_m = 0, max_m = 0;
  double last_second_mean_m = 0;  // mean over the last 15 frames (drift)
  // The longest run of consecutive frames whose mean joint error exceeds kOffTrack_m.
  int longest_off = 0;
  bool monotone = true;  // E never rose within a frame
  double points = 0, fit_points = 0;
  // Medians over frames, milliseconds of CPU time.
  double subsample_ms = 0, correspondence_ms = 0, hierarchical_ms = 0, global_ms = 0, total_ms = 0;
  double passes = 0;
  // The whole frame's time, mean and 95th percentile: limb searches and recoveries run in few
  // frames, so the median leaves them out.
  double total_mean_ms = 0, total_p95_ms = 0;
};

inline double percentile(std::vector<double> v, double p) {
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  const double k = p * double(v.size() - 1);
  const auto i = std::size_t(k);
  return i + 1 < v.size() ? v[i] + (k - double(i)) * (v[i + 1] - v[i]) : v.back();
}

inline double joint_error_m(const std::vector<Eigen::Vector3d>& a,
                            const std::vector<Eigen::Vector3d>& b) {
  double s = 0;
  for (std::size_t j = 0; j < a.size(); ++j)
    s += (a[j] - b[j]).norm();
  return s / double(a.size());
}

// Tracks `frames` frames at `fps` from t0_s: the tracker starts from frame 0's true pose, or
// from `start` when given (a pose of the tracker's own skeleton, which must have the truth's
// links in the truth's order: joint errors compare them link by link). `corrupt(frame, cloud)`,
// when set, may spoil a frame's cloud before tracking; when it returns true the frame is left out
// of the error figures. `on_frame` sees every result.
inline TrackingSummary run_tracking(skeleton::ArticulatedTracker& tracker,
                                    const FrameSource& source, int frames, double fps, double t0_s,
                                    const std::function<bool(int, core::PointCloud&)>& corrupt = {},
                                    const std::function<void(int, const skeleton::TrackResult&,
                                                             const TrackingFrame&)>& on_frame = {},
                                    const core::Pose* start = nullptr) {
  TrackingSummary s;
  std::vector<double> sub, cor, hie, glo, tot, pas, pts, fit;
  for (int i = 0; i < frames; ++i) {
    const double t = t0_s + i / fps;
    TrackingFrame f = source(i, t);
    if (i == 0) {
      tracker.initialise(f.cloud, start ? *start : f.truth.pose, t);
      continue;
    }
    const bool corrupted = corrupt && corrupt(i, f.cloud);
    const skeleton::TrackResult r = tracker.track(f.cloud, t);
    ++s.frames;
    if (on_frame)
      on_frame(i, r, f);
    for (std::size_t e = 1; e < r.stats.errors.size(); ++e)
      if (r.stats.errors[e] > r.stats.errors[e - 1])
        s.monotone = false;
    if (r.state == skeleton::TrackState::kLost)
      ++s.lost;
    if (r.state == skeleton::TrackState::kRecovered)
      ++s.recovered;
    if (corrupted)
      continue;
    sub.push_back(r.stats.subsample_ms);
    cor.push_back(r.stats.correspondence_ms);
    hie.push_back(r.stats.hierarchical_ms);
    glo.push_back(r.stats.global_ms);
    tot.push_back(r.stats.total_ms);
    pas.push_back(r.stats.passes);
    pts.push_back(double(r.stats.input_points));
    fit.push_back(double(r.stats.fit_points));
    double frame_sum = 0;
    for (std::size_t j = 0; j < r.joint_positions_m.size(); ++j) {
      const double e = (r.joint_positions_m[j] - f.truth.joint_positions_m[j]).norm();
      s.joint_errors_m.push_back(e);
      frame_sum += e;
    }
    s.frame_errors_m.push_back(frame_sum / double(r.joint_positions_m.size()));
  }
  for (int k = 0, run = 0; k < int(s.frame_errors_m.size()); ++k) {
    run = s.frame_errors_m[std::size_t(k)] > kOffTrack_m ? run + 1 : 0;
    s.longest_off = std::max(s.longest_off, run);
  }
  const metrics::DistanceSummary e = metrics::summarise_distances(s.joint_errors_m);
  s.mean_m = e.mean_m;
  s.p95_m = e.p95_m;
  s.max_m = e.max_m;
  const std::size_t tail = std::min<std::size_t>(15, s.frame_errors_m.size());
  for (std::size_t k = s.frame_errors_m.size() - tail; k < s.frame_errors_m.size(); ++k)
    s.last_second_mean_m += s.frame_errors_m[k] / double(tail);
  s.subsample_ms = percentile(sub, 0.5);
  s.correspondence_ms = percentile(cor, 0.5);
  s.hierarchical_ms = percentile(hie, 0.5);
  s.global_ms = percentile(glo, 0.5);
  s.total_ms = percentile(tot, 0.5);
  s.total_p95_ms = percentile(tot, 0.95);
  for (const double t : tot)
    s.total_mean_ms += t / double(tot.size());
  s.passes = percentile(pas, 0.5);
  s.points = percentile(pts, 0.5);
  s.fit_points = percentile(fit, 0.5);
  return s;
}

inline void print_summary(const std::string& what, const TrackingSummary& s) {
  std::printf(
      "%-44s %4d frames %6.0f pts (Q %5.0f)  joint error mean %5.1f mm  95th %5.1f mm  max "
      "%6.1f mm  last 1 s %5.1f mm  lost %d  monotone %s  %5.2f ms/frame (%.0f passes; mean "
      "%.1f, 95th %.1f ms)\n",
      what.c_str(), s.frames, s.points, s.fit_points, 1e3 * s.mean_m, 1e3 * s.p95_m, 1e3 * s.max_m,
      1e3 * s.last_second_mean_m, s.lost, s.monotone ? "yes" : "NO", s.total_ms, s.passes,
      s.total_mean_ms, s.total_p95_ms);
}

}  // namespace ti::test
