// Accuracy and speed of articulated skeleton tracking (lib/skeleton/tracker.h). Run from the
// project root:
//   build/tests/bench_tracking --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// It first prints the accuracy table (joint position error against the studio's true pose, per
// sequence and input; --speed-only leaves it out; --starts adds the CMU clips tracked from 6
// starts each from body samples, --fused-starts from fused true depth too; the CMU clips also on
// the MakeHuman body of ../shared/data; --stereo-noise prints instead what the titrinocular
// depth's noise costs), then times one frame of tracking; docs/benchmarks.md quotes the medians.
// Instead of the table, --stereo-starts tracks the CMU clips from fused titrinocular depth from 6
// starts each on both bodies, and --motions the project's own motions (tests/data/motion) from
// all three inputs; with them, --cache DIR keeps the stereo clouds, --frames N, --body NAME,
// --no-views, --per-joint, --trace, --true-model and --option NAME=VALUE (set_option) shape
// the runs. --body NAME and --option limit and shape --starts and --fused-starts too; --no-table
// leaves the first table out.
//
// Goals: mean joint error at most 3 cm, 95th percentile at most 6 cm, no drift; 100 frames/s or
// more at 75,000 points on one core.
//
// - BM_Track/0: the procedural form from 75,000 body samples per frame (frames cycled over a
//   recorded 2 s, the tracker carried on from frame to frame). Counters: points, fit points, the
//   CPU time per stage (subsample, correspondence, hierarchical, global) in ms, and the
//   correspondence passes per frame and how many of their steps were rejected.
// - BM_Track/1: the same from the fused titrinocular depth of 12 clusters (about 113,000 points).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/shared_data.h"
#include "common/stereo_clip.h"
#include "common/tracking_sources.h"
#include "skeleton/occupancy_grid.h"
#include "skeleton/tracker.h"

namespace {

// A CMU clip of ../shared/data, or nothing (and a line saying so) when it is missing.
std::optional<ti::studio::StudioSettings> cmu(const char* name) {
  ti::studio::StudioSettings s;
  s.motion_path = ti::test::shared_data(std::filesystem::path("mocap/cmu") / name).string();
  if (std::filesystem::exists(s.motion_path))
    return s;
  std::printf("%s: missing, skipped\n", s.motion_path.c_str());
  return std::nullopt;
}

// A clip of `settings` from body samples, fused true depth and fused titrinocular depth.
void print_clip(const ti::studio::StudioSettings& settings, const std::string& label) {
  const auto performer = ti::test::make_performer(settings);
  const int frames = int(*performer->motion().duration_s() * 15);
  ti::skeleton::ArticulatedTracker tracker(performer->skeleton());
  ti::test::print_summary(
      label + ", body samples",
      ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), frames, 15, 0));
  ti::test::StudioViews views(settings);
  ti::skeleton::ArticulatedTracker fused(performer->skeleton());
  fused.set_views(ti::test::rig_views(views.rig));
  ti::test::print_summary(
      label + ", fused true depth",
      ti::test::run_tracking(fused, ti::test::fused_truth_source(views), frames, 15, 0));
  ti::skeleton::ArticulatedTracker stereo(performer->skeleton());
  stereo.set_views(ti::test::rig_views(views.rig));
  ti::test::print_summary(
      label + ", fused titrinocular depth",
      ti::test::run_tracking(stereo, ti::test::fused_stereo_source(views), frames, 15, 0));
}

void print_accuracy() {
  std::printf("Joint position error against the true pose (15 frames/s):\n");
  const auto tai_chi = ti::test::make_performer({});
  {
    ti::skeleton::ArticulatedTracker tracker(tai_chi->skeleton());
    ti::test::print_summary(
        "tai chi, body samples (1000 frames)",
        ti::test::run_tracking(tracker, ti::test::body_source(*tai_chi, 75000), 1000, 15, 0));
  }
  for (const char* name : {"131_01.bvh", "131_02.bvh"})
    if (const auto settings = cmu(name))
      print_clip(*settings, name);
  {
    ti::test::StudioViews views;
    ti::skeleton::ArticulatedTracker tracker(tai_chi->skeleton());
    tracker.set_views(ti::test::rig_views(views.rig));
    ti::test::print_summary(
        "tai chi, fused true depth (300 frames)",
        ti::test::run_tracking(tracker, ti::test::fused_truth_source(views), 300, 15, 0));
  }
  {
    ti::test::StudioViews views;
    ti::skeleton::ArticulatedTracker tracker(tai_chi->skeleton());
    tracker.set_views(ti::test::rig_views(views.rig));
    ti::test::print_summary(
        "tai chi, fused titrinocular depth (150 frames)",
        ti::test::run_tracking(tracker, ti::test::fused_stereo_source(views), 150, 15, 0));
  }
  // Another body, which the tracker was not tuned on: MakeHuman's base mesh (its own skeleton and
  // proportions; shirt and leggings, but no tunic).
  const std::filesystem::path makehuman = ti::test::shared_data("body/makehuman");
  if (!std::filesystem::exists(makehuman / "base.obj")) {
    std::printf("%s: missing, skipped\n", makehuman.c_str());
  } else {
    for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
      auto settings = cmu(name);
      if (!settings)
        continue;
      settings->body = makehuman.string();
      print_clip(*settings, std::string(name) + ", MakeHuman");
    }
  }
  std::fflush(stdout);
}

// The CMU clips tracked from 6 starts each (0 to 3.5 s), a distribution rather than one run:
// tracking is chaotic (a limb lost in one frame changes everything after it). `fused` adds the
// 12 clusters' fused true depth (a few minutes). `options` are the --option settings.
void print_starts(bool fused, const std::string& only_body,
                  const ti::skeleton::TrackerOptions& options) {
  std::printf("CMU clips from several starts (mean / 95th joint error, mm):\n");
  const std::filesystem::path makehuman = ti::test::shared_data("body/makehuman");
  for (const char* body : {"procedural", "makehuman"})
    for (int kind = 0; kind < (fused ? 2 : 1); ++kind) {
      if (only_body != "all" && only_body != body)
        continue;
      if (std::string_view(body) == "makehuman" && !std::filesystem::exists(makehuman / "base.obj"))
        continue;
      std::vector<double> means, p95s;
      for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
        auto settings = cmu(name);
        if (!settings)
          continue;
        if (std::string_view(body) == "makehuman")
          settings->body = makehuman.string();
        const ti::studio::StudioSettings& s = *settings;
        const auto performer = ti::test::make_performer(s);
        std::unique_ptr<ti::test::StudioViews> views;
        if (kind == 1)
          views = std::make_unique<ti::test::StudioViews>(s);
        const double duration = *performer->motion().duration_s();
        std::printf("  %s, %s body, %s:", name, body, kind ? "fused true depth" : "body samples");
        for (const double t0 : {0.0, 0.7, 1.4, 2.1, 2.8, 3.5}) {
          ti::skeleton::ArticulatedTracker tracker(performer->skeleton(), options);
          if (kind)
            tracker.set_views(ti::test::rig_views(views->rig));
          const auto source = kind ? ti::test::fused_truth_source(*views)
                                   : ti::test::body_source(*performer, 75000);
          const auto r = ti::test::run_tracking(tracker, source, int((duration - t0) * 15), 15, t0);
          std::printf("  %.1f s: %.1f / %.1f", t0, 1e3 * r.mean_m, 1e3 * r.p95_m);
          std::fflush(stdout);
          means.push_back(r.mean_m);
          p95s.push_back(r.p95_m);
        }
        std::printf("\n");
      }
      if (means.empty())
        continue;
      std::size_t within = 0;
      for (std::size_t i = 0; i < means.size(); ++i)
        within += means[i] <= 0.03 && p95s[i] <= 0.06;
      std::printf(
          "  %s body, %s: median %.1f / %.1f, worst %.1f / %.1f; %zu of %zu runs within 30 / "
          "60\n",
          body, kind ? "fused true depth" : "body samples", 1e3 * ti::test::percentile(means, 0.5),
          1e3 * ti::test::percentile(p95s, 0.5), 1e3 * ti::test::percentile(means, 1),
          1e3 * ti::test::percentile(p95s, 1), within, means.size());
    }
  std::fflush(stdout);
}

// What the titrinocular depth's noise costs: the CMU clips tracked from fused titrinocular
// depth, from only those of its points within 1 cm of the true surface, from fused true depth, and
// from fused true depth only where titrinocular depth has a point near (its coverage, about
// 5-10 mm: a point in the same 5 mm cell or one of the 26 around it). The same frames for all four.
void print_stereo_noise() {
  std::printf("What stereo noise costs (the same frames from four inputs):\n");
  for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
    const auto settings = cmu(name);
    if (!settings)
      continue;
    const auto performer = ti::test::make_performer(*settings);
    const int frames = int(*performer->motion().duration_s() * 15);
    ti::test::StudioViews views(*settings);
    const auto stereo = ti::test::fused_stereo_source(views);
    const auto truth = ti::test::fused_truth_source(views);
    std::vector<std::array<ti::test::TrackingFrame, 4>> clip(static_cast<std::size_t>(frames));
    double kept_near = 0, kept_covered = 0;
    for (int i = 0; i < frames; ++i) {
      auto& r = clip[std::size_t(i)];
      r[0] = stereo(i, i / 15.0);
      r[2] = truth(i, i / 15.0);
      const ti::metrics::SurfaceDistance surface = views.surface(r[0].truth);
      const ti::core::PointCloud& s = r[0].cloud;
      std::vector<Eigen::Vector3f> near;
      for (std::size_t k = 0; k < s.size(); ++k)
        if (surface.distance(s.position(k)) <= 0.01) {
          r[1].cloud.push_back(s.position(k), s.colour(k), s.cluster(k));
          near.push_back(s.position(k));
        }
      ti::skeleton::OccupancyGrid grid;
      grid.build(near, 0.005);
      const ti::core::PointCloud& t = r[2].cloud;
      for (std::size_t k = 0; k < t.size(); ++k)
        if (grid.near(t.position(k)))
          r[3].cloud.push_back(t.position(k), t.colour(k), t.cluster(k));
      r[1].truth = r[3].truth = r[0].truth;
      kept_near += double(r[1].cloud.size()) / double(std::max<std::size_t>(1, s.size()));
      kept_covered += double(r[3].cloud.size()) / double(std::max<std::size_t>(1, t.size()));
    }
    std::printf(
        "  %s: %.0f %% of the titrinocular points lie within 1 cm of the true surface; "
        "%.0f %% of the true points have one of them near\n",
        name, 100 * kept_near / frames, 100 * kept_covered / frames);
    const char* inputs[4] = {"fused titrinocular depth", "titrinocular within 1 cm",
                             "fused true depth", "true depth, titrinocular coverage"};
    for (std::size_t v = 0; v < 4; ++v) {
      ti::skeleton::ArticulatedTracker tracker(performer->skeleton());
      const ti::test::FrameSource source = [&clip, v](int i, double) {
        return clip[std::size_t(i)][v];
      };
      ti::test::print_summary(std::string(name) + ", " + inputs[v],
                              ti::test::run_tracking(tracker, source, frames, 15, 0));
      std::fflush(stdout);
    }
  }
}

// Options of the --stereo-starts table.
struct StereoStarts {
  std::filesystem::path cache;  // --cache DIR: keep the clips' stereo clouds there
  int max_frames = 0;           // --frames N: track at most N frames from each start (0: all)
  std::string body = "all";     // --body procedural|makehuman|all
  bool views = true;            // --no-views: without the free-space term
  bool per_joint = false;       // --per-joint: also each joint's mean error over the runs
  ti::skeleton::TrackerOptions tracker;  // --option NAME=VALUE (see set_option)
  bool trace = false;       // --trace: a line per frame (state, error, worst joint, fit)
  bool true_model = false;  // --true-model: the model from fused true depth of the start frame
};

// --option NAME=VALUE: one of the tracker's options, for experiments. Returns false for an
// unknown name.
bool set_option(ti::skeleton::TrackerOptions& o, std::string_view text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos)
    return false;
  const std::string name(text.substr(0, eq));
  const double v = std::atof(std::string(text.substr(eq + 1)).c_str());
  if (name == "free-space")
    o.free_space_fraction = v;
  else if (name == "free-margin")
    o.free_space.margin_m = v;
  else if (name == "free-dilation")
    o.free_space.dilation = int(v);
  else if (name == "exclusive-support")
    o.exclusive_support = v != 0;
  else if (name == "uncovered")
    o.uncovered_fraction = v;
  else if (name == "refine-interval")
    o.refine_interval = int(v);
  else if (name == "refine-radius")
    o.refine_radius_m = v;
  else if (name == "max-rms")
    o.max_rms_m = v;
  else if (name == "relative-rms")
    o.relative_rms = v;
  else if (name == "huber")
    o.huber_m = v;
  else if (name == "limb-support")
    o.limb_support = v;
  else if (name == "max-rejections")
    o.global_max_rejections = int(v);
  else if (name == "global-iterations")
    o.global_iterations = int(v);
  else
    return false;
  return true;
}

// The CMU clips from fused titrinocular depth, from 6 starts each (frames 0, 10, 21, 31, 42 and
// 52: 0 to 3.5 s), on both bodies. Each clip's stereo is computed once (or read from the cache)
// and every start tracks its frames.
void print_stereo_starts(const StereoStarts& o) {
  std::printf(
      "CMU clips from several starts, fused titrinocular depth (mean / 95th joint error, "
      "mm; longest run of frames off by more than %.0f mm)%s:\n",
      1e3 * ti::test::kOffTrack_m, o.views ? "" : ", no free space");
  const std::filesystem::path makehuman = ti::test::shared_data("body/makehuman");
  const std::vector<ti::core::Camera> views = ti::test::rig_views(ti::studio::make_studio_rig());
  for (const char* body : {"procedural", "makehuman"}) {
    if (o.body != "all" && o.body != body)
      continue;
    std::vector<double> means, p95s;
    std::vector<int> offs;
    std::vector<double> joint_sum;
    std::vector<std::string> joint_names;
    double joint_frames = 0;
    for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
      auto settings = cmu(name);
      if (!settings)
        continue;
      if (std::string_view(body) == "makehuman") {
        if (!std::filesystem::exists(makehuman / "base.obj")) {
          std::printf("%s: missing, skipped\n", makehuman.c_str());
          continue;
        }
        settings->body = makehuman.string();
      }
      const auto performer = ti::test::make_performer(*settings);
      const int frames = int(*performer->motion().duration_s() * 15);
      const std::string label = std::string(name).substr(0, 6) + "-" + body;
      const std::vector<ti::core::PointCloud> clip =
          ti::test::stereo_clip(*settings, label, frames, 15, o.cache);
      std::printf("  %s, %s body:", name, body);
      for (const int start : {0, 10, 21, 31, 42, 52}) {
        ti::skeleton::ArticulatedTracker tracker(performer->skeleton(), o.tracker);
        if (o.views)
          tracker.set_views(views);
        std::unique_ptr<ti::test::StudioViews> tv;
        ti::test::FrameSource truth_source;
        if (o.true_model) {
          tv = std::make_unique<ti::test::StudioViews>(*settings);
          truth_source = ti::test::fused_truth_source(*tv);
        }
        const ti::test::FrameSource source = [&](int i, double t) {
          ti::test::TrackingFrame f;
          if (i == 0 && truth_source)
            return truth_source(i, t);
          f.cloud = clip[std::size_t(start + i)];
          f.truth = performer->pose(t);
          return f;
        };
        int n = frames - start;
        if (o.max_frames > 0)
          n = std::min(n, o.max_frames);
        std::function<void(int, const ti::skeleton::TrackResult&, const ti::test::TrackingFrame&)>
            per_joint;
        if (o.per_joint || o.trace)
          per_joint = [&](int, const ti::skeleton::TrackResult& r,
                          const ti::test::TrackingFrame& f) {
            joint_sum.resize(r.joint_positions_m.size(), 0);
            for (std::size_t j = 0; j < r.joint_positions_m.size(); ++j)
              joint_sum[j] += (r.joint_positions_m[j] - f.truth.joint_positions_m[j]).norm();
            joint_frames += 1;
            if (o.trace) {
              double e = 0, worst = 0;
              std::size_t wj = 0;
              for (std::size_t j = 0; j < r.joint_positions_m.size(); ++j) {
                const double d = (r.joint_positions_m[j] - f.truth.joint_positions_m[j]).norm();
                e += d / double(r.joint_positions_m.size());
                if (d > worst) {
                  worst = d;
                  wj = j;
                }
              }
              std::printf(
                  "\n    frame %3d %-9s err %5.1f worst %s %5.1f matched %.2f rms %.1f E "
                  "%.1f->%.1f "
                  "limbs %d/%d hyp %d",
                  int(joint_frames), ti::skeleton::state_name(r.state), 1e3 * e,
                  joint_names[wj].c_str(), 1e3 * worst, r.stats.matched_fraction,
                  1e3 * r.stats.rms_m, r.stats.errors.front(), r.stats.errors.back(),
                  r.stats.limbs_found, r.stats.limbs_searched, r.stats.hypotheses);
            }
          };
        if (joint_names.empty())
          for (const ti::core::Link& l : performer->skeleton().links)
            joint_names.push_back(l.name);
        const auto r = ti::test::run_tracking(tracker, source, n, 15, start / 15.0, {}, per_joint);
        std::printf("  %.1f s: %.1f / %.1f (%d)", start / 15.0, 1e3 * r.mean_m, 1e3 * r.p95_m,
                    r.longest_off);
        std::fflush(stdout);
        means.push_back(r.mean_m);
        p95s.push_back(r.p95_m);
        offs.push_back(r.longest_off);
      }
      std::printf("\n");
    }
    if (means.empty())
      continue;
    std::size_t within = 0, held = 0;
    double mean_of_means = 0;
    for (std::size_t i = 0; i < means.size(); ++i) {
      within += means[i] <= 0.03 && p95s[i] <= 0.06;
      held += offs[i] <= 5;
      mean_of_means += means[i] / double(means.size());
    }
    std::printf(
        "  %s body: median %.1f / %.1f, worst %.1f / %.1f, mean of means %.1f; %zu of %zu runs "
        "within 30 / 60, %zu never off for more than 5 frames\n",
        body, 1e3 * ti::test::percentile(means, 0.5), 1e3 * ti::test::percentile(p95s, 0.5),
        1e3 * ti::test::percentile(means, 1), 1e3 * ti::test::percentile(p95s, 1),
        1e3 * mean_of_means, within, means.size(), held);
    if (o.per_joint && joint_frames > 0) {
      std::printf("  mean error per joint:");
      for (std::size_t j = 0; j < joint_sum.size(); ++j)
        std::printf(" %s %.0f", joint_names[j].c_str(), 1e3 * joint_sum[j] / joint_frames);
      std::printf("\n");
    }
    std::fflush(stdout);
  }
}

// The project's own motions (tests/data/motion: a fast turn, a deep crouch, side steps with the
// legs crossing, arm swings and kicks; a Mixamo-named skeleton in centimetres, unlike CMU's),
// which the tracker was never tuned on, on both bodies, from body samples, fused true depth and
// fused titrinocular depth.
void print_motions(const StereoStarts& o) {
  std::printf(
      "The project's own motions (mean / 95th joint error, mm; longest run off by more "
      "than %.0f mm):\n",
      1e3 * ti::test::kOffTrack_m);
  const std::filesystem::path dir = ti::test::source_root() / "tests/data/motion";
  const std::filesystem::path makehuman = ti::test::shared_data("body/makehuman");
  const std::vector<ti::core::Camera> views = ti::test::rig_views(ti::studio::make_studio_rig());
  std::vector<double> means[3], p95s[3];
  const char* inputs[3] = {"body samples", "fused true depth", "fused titrinocular depth"};
  for (const char* body : {"procedural", "makehuman"}) {
    if (o.body != "all" && o.body != body)
      continue;
    if (std::string_view(body) == "makehuman" && !std::filesystem::exists(makehuman / "base.obj"))
      continue;
    for (const char* name : {"spin", "crouch", "cross-step", "swing"}) {
      ti::studio::StudioSettings settings;
      settings.motion_path = (dir / (std::string(name) + ".bvh")).string();
      if (std::string_view(body) == "makehuman")
        settings.body = makehuman.string();
      const auto performer = ti::test::make_performer(settings);
      int frames = int(*performer->motion().duration_s() * 15);
      if (o.max_frames > 0)
        frames = std::min(frames, o.max_frames);
      const std::string label = std::string(name) + "-" + body;
      ti::test::StudioViews truth_views(settings);
      const std::vector<ti::core::PointCloud> clip =
          ti::test::stereo_clip(settings, label, frames, 15, o.cache);
      const ti::test::FrameSource sources[3] = {ti::test::body_source(*performer, 75000),
                                                ti::test::fused_truth_source(truth_views),
                                                [&](int i, double t) {
                                                  ti::test::TrackingFrame f;
                                                  f.cloud = clip[std::size_t(i)];
                                                  f.truth = performer->pose(t);
                                                  return f;
                                                }};
      std::printf("  %-10s %-10s", name, body);
      for (int k = 0; k < 3; ++k) {
        ti::skeleton::ArticulatedTracker tracker(performer->skeleton(), o.tracker);
        if (k > 0 && o.views)
          tracker.set_views(views);
        const auto r = ti::test::run_tracking(tracker, sources[k], frames, 15, 0);
        std::printf("  %s %.1f / %.1f (%d)", inputs[k], 1e3 * r.mean_m, 1e3 * r.p95_m,
                    r.longest_off);
        std::fflush(stdout);
        means[k].push_back(r.mean_m);
        p95s[k].push_back(r.p95_m);
      }
      std::printf("\n");
    }
  }
  for (int k = 0; k < 3; ++k) {
    std::size_t within = 0;
    for (std::size_t i = 0; i < means[k].size(); ++i)
      within += means[k][i] <= 0.03 && p95s[k][i] <= 0.06;
    if (!means[k].empty())
      std::printf("  %s: median %.1f / %.1f, worst %.1f / %.1f; %zu of %zu runs within 30 / 60\n",
                  inputs[k], 1e3 * ti::test::percentile(means[k], 0.5),
                  1e3 * ti::test::percentile(p95s[k], 0.5), 1e3 * ti::test::percentile(means[k], 1),
                  1e3 * ti::test::percentile(p95s[k], 1), within, means[k].size());
  }
  std::fflush(stdout);
}

constexpr int kFrames = 30;

struct Recorded {
  std::vector<ti::test::TrackingFrame> body, stereo;
};

const Recorded& recorded() {
  static Recorded r = [] {
    Recorded rec;
    const auto performer = ti::test::make_performer({});
    const auto body = ti::test::body_source(*performer, 75000);
    ti::test::StudioViews views;
    const auto stereo = ti::test::fused_stereo_source(views);
    for (int i = 0; i < kFrames; ++i) {
      rec.body.push_back(body(i, 4.0 + i / 15.0));
      rec.stereo.push_back(stereo(i, 4.0 + i / 15.0));
    }
    return rec;
  }();
  return r;
}

void BM_Track(benchmark::State& state) {
  const auto& frames = state.range(0) == 0 ? recorded().body : recorded().stereo;
  ti::skeleton::ArticulatedTracker tracker(ti::studio::performer_skeleton());
  if (state.range(0) == 1)
    tracker.set_views(ti::test::rig_views(ti::studio::make_studio_rig()));
  tracker.initialise(frames[0].cloud, frames[0].truth.pose, 4.0);
  // Forwards then backwards through the recording, so the motion stays continuous.
  int i = 1, step = 1;
  double t = 4.0;
  ti::skeleton::FrameStats sum;
  std::int64_t n = 0;
  for (auto _ : state) {
    t += 1 / 15.0;
    const ti::skeleton::TrackResult r = tracker.track(frames[std::size_t(i)].cloud, t);
    benchmark::DoNotOptimize(r.pose.root_position_m);
    sum.subsample_ms += r.stats.subsample_ms;
    sum.correspondence_ms += r.stats.correspondence_ms;
    sum.hierarchical_ms += r.stats.hierarchical_ms;
    sum.global_ms += r.stats.global_ms;
    sum.limb_search_ms += r.stats.limb_search_ms;
    sum.fit_points += r.stats.fit_points;
    sum.passes += r.stats.passes;
    sum.rejected_steps += r.stats.rejected_steps;
    ++n;
    if (i + step < 0 || i + step >= kFrames)
      step = -step;
    i += step;
  }
  const double k = n ? 1.0 / double(n) : 0;
  state.counters["points"] = double(frames[0].cloud.size());
  state.counters["fit_points"] = double(sum.fit_points) * k;
  state.counters["passes"] = double(sum.passes) * k;
  state.counters["rejected"] = double(sum.rejected_steps) * k;
  state.counters["subsample_ms"] = sum.subsample_ms * k;
  state.counters["correspondence_ms"] = sum.correspondence_ms * k;
  state.counters["hierarchical_ms"] = sum.hierarchical_ms * k;
  state.counters["global_ms"] = sum.global_ms * k;
  state.counters["limb_search_ms"] = sum.limb_search_ms * k;
}
BENCHMARK(BM_Track)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bool accuracy = true, starts = false, fused_starts = false, stereo_noise = false;
  bool stereo_starts = false, motions = false, table = true;
  StereoStarts stereo;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool has_value = i + 1 < argc;
    stereo_starts = stereo_starts || a == "--stereo-starts";
    motions = motions || a == "--motions";
    table = table && a != "--no-table";
    stereo.views = stereo.views && a != "--no-views";
    stereo.per_joint = stereo.per_joint || a == "--per-joint";
    stereo.trace = stereo.trace || a == "--trace";
    stereo.true_model = stereo.true_model || a == "--true-model";
    if (a == "--cache" && has_value)
      stereo.cache = argv[++i];
    else if (a == "--frames" && has_value)
      stereo.max_frames = std::atoi(argv[++i]);
    else if (a == "--body" && has_value)
      stereo.body = argv[++i];
    else if (a == "--option" && has_value && !set_option(stereo.tracker, argv[++i])) {
      std::fprintf(stderr, "unknown tracker option: %s\n", argv[i]);
      return 2;
    }
    accuracy = accuracy && std::string_view(argv[i]) != "--speed-only";
    starts = starts || std::string_view(argv[i]) == "--starts";
    fused_starts = fused_starts || std::string_view(argv[i]) == "--fused-starts";
    stereo_noise = stereo_noise || std::string_view(argv[i]) == "--stereo-noise";
  }
  if (accuracy && stereo_noise)
    print_stereo_noise();
  else if (accuracy && table && !stereo_starts && !motions)
    print_accuracy();
  if (accuracy && (starts || fused_starts))
    print_starts(fused_starts, stereo.body, stereo.tracker);
  if (accuracy && stereo_starts)
    print_stereo_starts(stereo);
  if (accuracy && motions)
    print_motions(stereo);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
