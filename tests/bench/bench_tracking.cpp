// Accuracy and speed of articulated skeleton tracking (lib/skeleton/tracker.h). Run from the
// project root:
//   build/tests/bench_tracking --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// It first prints the accuracy table (joint position error against the studio's true pose, per
// sequence and input; --speed-only leaves it out; --starts adds the CMU clips tracked from 6
// starts each from body samples, --fused-starts from fused true depth too; the CMU clips also on
// the MakeHuman body of ../shared/data; --stereo-noise prints instead what the titrinocular
// depth's noise costs), then times one frame of tracking; docs/benchmarks.md quotes the medians.
//
// Goals: mean joint error at most 3 cm, 95th percentile at most 6 cm, no drift; 100 frames/s or
// more at 75,000 points on one core.
//
// - BM_Track/0: the procedural form from 75,000 body samples per frame (frames cycled over a
//   recorded 2 s, the tracker carried on from frame to frame). Counters: points, fit points, the
//   CPU time per stage (subsample, correspondence, hierarchical, global) in ms.
// - BM_Track/1: the same from the fused titrinocular depth of 12 clusters (about 113,000 points).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "common/shared_data.h"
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
  ti::test::print_summary(
      label + ", fused true depth",
      ti::test::run_tracking(fused, ti::test::fused_truth_source(views), frames, 15, 0));
  ti::skeleton::ArticulatedTracker stereo(performer->skeleton());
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
    ti::test::print_summary(
        "tai chi, fused true depth (300 frames)",
        ti::test::run_tracking(tracker, ti::test::fused_truth_source(views), 300, 15, 0));
  }
  {
    ti::test::StudioViews views;
    ti::skeleton::ArticulatedTracker tracker(tai_chi->skeleton());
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
// 12 clusters' fused true depth (a few minutes).
void print_starts(bool fused) {
  std::printf("CMU clips from several starts (mean / 95th joint error, mm):\n");
  for (int kind = 0; kind < (fused ? 2 : 1); ++kind) {
    std::vector<double> means, p95s;
    for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
      const auto settings = cmu(name);
      if (!settings)
        continue;
      const ti::studio::StudioSettings& s = *settings;
      const auto performer = ti::test::make_performer(s);
      std::unique_ptr<ti::test::StudioViews> views;
      if (kind == 1)
        views = std::make_unique<ti::test::StudioViews>(s);
      const double duration = *performer->motion().duration_s();
      std::printf("  %s, %s:", name, kind ? "fused true depth" : "body samples");
      for (const double t0 : {0.0, 0.7, 1.4, 2.1, 2.8, 3.5}) {
        ti::skeleton::ArticulatedTracker tracker(performer->skeleton());
        const auto source =
            kind ? ti::test::fused_truth_source(*views) : ti::test::body_source(*performer, 75000);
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
    std::printf("  %s: median %.1f / %.1f, worst %.1f / %.1f; %zu of %zu runs within 30 / 60\n",
                kind ? "fused true depth" : "body samples", 1e3 * ti::test::percentile(means, 0.5),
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
    ++n;
    if (i + step < 0 || i + step >= kFrames)
      step = -step;
    i += step;
  }
  const double k = n ? 1.0 / double(n) : 0;
  state.counters["points"] = double(frames[0].cloud.size());
  state.counters["fit_points"] = double(sum.fit_points) * k;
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
  for (int i = 1; i < argc; ++i) {
    accuracy = accuracy && std::string_view(argv[i]) != "--speed-only";
    starts = starts || std::string_view(argv[i]) == "--starts";
    fused_starts = fused_starts || std::string_view(argv[i]) == "--fused-starts";
    stereo_noise = stereo_noise || std::string_view(argv[i]) == "--stereo-noise";
  }
  if (accuracy && stereo_noise)
    print_stereo_noise();
  else if (accuracy)
    print_accuracy();
  if (accuracy && (starts || fused_starts))
    print_starts(fused_starts);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
