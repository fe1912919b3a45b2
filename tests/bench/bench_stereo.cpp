// Accuracy and speed of trinocular depth (lib/stereo). Run from the project root:
//   build/tests/bench_stereo --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// With --calibration RIG.yaml (e.g. ti-calibrate's result) it prints only the studio's accuracy
// table twice: with the true calibration, and with RIG's (the images still rendered with the
// true rig), as a real rig's depth depends on its calibration (docs/calibration.md).
// It first prints the accuracy tables (studio against ground truth, Middlebury Tsukuba), then
// times the depth computation, and quotes the medians in docs/benchmarks.md. OpenCV's own
// threads are switched off, so that one benchmark thread is one core.
//
// Goals: titrinocular at 60 frames/s or more per cluster at 320x240 on one core; how many
// clusters the 2-core machine keeps up with at 15 frames/s.
//
// - BM_ClusterDepth/C/W: one frame of studio cluster C at W x 3W/4 (the four camera images
//   rendered beforehand, 24 frames cycled): rectification, background, matching, output.
//   Counters: the time per stage.
// - BM_Tsukuba: the 384x288 Middlebury images with col2 and col4, no background subtraction.
// - BM_TwelveClustersTwoCores: all 12 clusters' frames on two threads (6 clusters each, 3 wide
//   and 3 narrow);
//   items = cluster frames; clusters_at_15fps = cluster frames per second / 15.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/middlebury.h"
#include "io/rig_file.h"
#include "stereo/depth_accuracy.h"
#include "stereo/trinocular.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"

namespace {

using ti::stereo::TrinocularDepth;

struct Recorded {
  std::vector<ti::studio::ClusterImages> plate, frames;
};

// Empty-studio plates and performer frames of one cluster, rendered once per process.
const Recorded& recorded(int cluster, int width, int frames = 24) {
  static std::map<std::tuple<int, int, int>, Recorded> cache;
  auto key = std::make_tuple(cluster, width, frames);
  auto it = cache.find(key);
  if (it != cache.end())
    return it->second;
  const ti::core::Rig rig = ti::studio::make_studio_rig({.width = width, .height = width * 3 / 4});
  ti::studio::StudioSettings settings;
  settings.cluster = cluster;
  ti::studio::Studio studio(settings, rig);
  Recorded r;
  std::uint64_t frame_key = 1;
  for (int i = 0; i < 10; ++i)
    r.plate.push_back(studio.render_empty(i / 15.0, frame_key++).images);
  for (int i = 0; i < frames; ++i)
    r.frames.push_back(
        studio.render(1.0 + i / 3.0, frame_key++, ti::studio::StudioOutput::kCluster, true).images);
  return cache.emplace(key, std::move(r)).first->second;
}

// `calibration`: the rig whose calibration the depth uses (null: the true one).
std::unique_ptr<TrinocularDepth> learnt_depth(int cluster, int width,
                                              const ti::core::Rig* calibration = nullptr) {
  const ti::core::Rig rig = ti::studio::make_studio_rig({.width = width, .height = width * 3 / 4});
  const ti::core::Cluster* c = calibration ? calibration->find(cluster) : &rig.clusters[cluster];
  if (!c)
    throw std::runtime_error("cluster " + std::to_string(cluster) + " is not in the calibration");
  auto depth = std::make_unique<TrinocularDepth>(*c);
  ti::core::RgbdFrame out;
  for (const auto& im : recorded(cluster, width).plate)
    depth->process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
  return depth;
}

void BM_ClusterDepth(benchmark::State& state) {
  const int cluster = int(state.range(0)), width = int(state.range(1));
  const Recorded& r = recorded(cluster, width);
  auto depth = learnt_depth(cluster, width);
  ti::core::RgbdFrame out;
  std::size_t i = 0;
  double rectify = 0, background = 0, match = 0, output = 0;
  int hypotheses = 0;
  for (auto _ : state) {
    const auto& im = r.frames[i++ % r.frames.size()];
    const ti::stereo::TrinocularStats s =
        depth->process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
    rectify += s.rectify_ms;
    background += s.background_ms;
    match += s.match_ms;
    output += s.output_ms;
    hypotheses = s.match.hypotheses;
  }
  const double n = double(state.iterations());
  state.counters["rectify_ms"] = rectify / n;
  state.counters["background_ms"] = background / n;
  state.counters["match_ms"] = match / n;
  state.counters["output_ms"] = output / n;
  state.counters["hypotheses"] = hypotheses;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClusterDepth)
    ->Args({0, 320})
    ->Args({1, 320})
    ->Args({0, 640})
    ->Args({1, 640})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Tsukuba(benchmark::State& state) {
  if (!std::filesystem::exists(ti::test::tsukuba_dir())) {
    state.SkipWithError("missing ../shared/data/stereo/tsukuba");
    return;
  }
  TrinocularDepth depth(ti::test::tsukuba_cluster(4, 2),
                        {.background = {.mode = ti::stereo::BackgroundMode::kNone},
                         .matcher = {.min_depth_m = 3.0, .max_depth_m = 20.0, .fill_holes = true}});
  const std::array<cv::Mat, 3> gray = {ti::test::read_gray(ti::test::tsukuba_view(3)),
                                       ti::test::read_gray(ti::test::tsukuba_view(4)),
                                       ti::test::read_gray(ti::test::tsukuba_view(2))};
  const cv::Mat colour = ti::test::read_rgb(ti::test::tsukuba_view(3));
  ti::core::RgbdFrame out;
  for (auto _ : state)
    depth.process(gray, colour, out);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Tsukuba)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TwelveClustersTwoCores(benchmark::State& state) {
  std::vector<std::unique_ptr<TrinocularDepth>> depth;
  for (int c = 0; c < 12; ++c)
    depth.push_back(learnt_depth(c, 320));
  constexpr int kFrames = 8;
  for (auto _ : state) {
    // Each thread takes three wide and three narrow clusters (0, 1, 4, 5, 8, 9 and the others),
    // so that both have the same work.
    auto work = [&](int first) {
      ti::core::RgbdFrame out;
      for (int f = 0; f < kFrames; ++f)
        for (int c = 2 * first; c < 12; c += (c % 2 == 0 ? 1 : 3)) {
          const auto& im = recorded(c, 320).frames[std::size_t(f)];
          depth[std::size_t(c)]->process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
        }
    };
    std::thread a(work, 0), b(work, 1);
    a.join();
    b.join();
  }
  const double frames = double(state.iterations()) * 12 * kFrames;
  state.SetItemsProcessed(std::int64_t(frames));
  state.counters["clusters_at_15fps"] =
      benchmark::Counter(frames / 15.0, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TwelveClustersTwoCores)->Unit(benchmark::kMillisecond)->UseRealTime();

// `studio_only`: the studio table alone (not the CMU motions and Tsukuba).
void print_accuracy(const ti::core::Rig* calibration = nullptr, bool studio_only = false) {
  std::printf("Studio, 320x240, 24 frames per cluster (t = 1 to 8.7 s), against true depth%s:\n",
              calibration ? ", with the given calibration" : "");
  std::printf("%-8s %-5s %9s %10s %8s %10s %12s\n", "cluster", "hyp", "coverage", "median", "95th",
              "off >10%", "false depth");
  ti::stereo::DepthAccuracyPool all;
  for (int c = 0; c < 12; ++c) {
    auto depth = learnt_depth(c, 320, calibration);
    ti::stereo::DepthAccuracyPool pool;
    ti::core::RgbdFrame out;
    for (const auto& im : recorded(c, 320).frames) {
      depth->process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
      pool.add(out.depth_mm, im.true_depth_mm);
      all.add(out.depth_mm, im.true_depth_mm);
    }
    const ti::stereo::DepthAccuracy a = pool.result();
    std::printf("%-8d %-5d %8.1f%% %9.2f%% %7.2f%% %9.2f%% %11.2f%%\n", c, depth->hypotheses(),
                100 * a.coverage, 100 * a.median_rel_error, 100 * a.p95_rel_error,
                100 * a.wrong_10_percent, 100 * a.false_depth_rate);
  }
  const ti::stereo::DepthAccuracy a = all.result();
  std::printf(
      "%-8s %-5s %8.1f%% %9.2f%% %7.2f%% %9.2f%% %11.2f%%   (goals: >= 85, <= 2, -, <= 2)\n", "all",
      "", 100 * a.coverage, 100 * a.median_rel_error, 100 * a.p95_rel_error,
      100 * a.wrong_10_percent, 100 * a.false_depth_rate);
  if (studio_only)
    return;
  // The CMU motion files: the same, pooled over the 12 clusters, 12 frames each.
  const std::filesystem::path cmu = ti::test::shared_data("mocap/cmu");
  if (std::filesystem::is_directory(cmu)) {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(cmu))
      if (e.path().extension() == ".bvh")
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    const ti::core::Rig rig = ti::studio::make_studio_rig();
    for (const auto& file : files) {
      ti::stereo::DepthAccuracyPool pool;
      std::string worst;
      double worst_coverage = 2;
      for (int c = 0; c < 12; ++c) {
        ti::studio::StudioSettings settings;
        settings.cluster = c;
        settings.motion_path = file.string();
        ti::studio::Studio studio(settings, rig);
        TrinocularDepth depth(rig.clusters[std::size_t(c)]);
        ti::stereo::DepthAccuracyPool cluster_pool;
        ti::core::RgbdFrame out;
        std::uint64_t key = 1;
        for (int i = 0; i < 10; ++i) {
          const auto im = studio.render_empty(i / 15.0, key++).images;
          depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
        }
        for (int i = 0; i < 12; ++i) {
          const double t = 1.0 + i * (studio.duration_s().value_or(10) - 1.0) / 12;
          const auto im = studio.render(t, key++, ti::studio::StudioOutput::kCluster, true).images;
          depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
          pool.add(out.depth_mm, im.true_depth_mm);
          cluster_pool.add(out.depth_mm, im.true_depth_mm);
        }
        const double cov = cluster_pool.result().coverage;
        if (cov < worst_coverage) {
          worst_coverage = cov;
          worst = "cluster " + std::to_string(c);
        }
      }
      const ti::stereo::DepthAccuracy a = pool.result();
      std::printf(
          "%s, 12 clusters x 12 frames: coverage %.1f %%, median %.2f %%, 95th %.2f %%, "
          "off by >10 %% %.2f %%; lowest coverage %.1f %% (%s)\n",
          file.filename().c_str(), 100 * a.coverage, 100 * a.median_rel_error,
          100 * a.p95_rel_error, 100 * a.wrong_10_percent, 100 * worst_coverage, worst.c_str());
    }
  }
  if (!std::filesystem::exists(ti::test::tsukuba_dir())) {
    std::printf("Tsukuba: missing %s\n", ti::test::tsukuba_dir().c_str());
    return;
  }
  const cv::Mat truth = ti::test::read_gray(ti::test::tsukuba_dir() / "truedisp.row3.col3.pgm");
  for (auto [second, third] : {std::pair{4, 2}, std::pair{5, 1}}) {
    TrinocularDepth depth(
        ti::test::tsukuba_cluster(second, third),
        {.background = {.mode = ti::stereo::BackgroundMode::kNone},
         .matcher = {.min_depth_m = 3.0, .max_depth_m = 20.0, .fill_holes = true}});
    ti::core::RgbdFrame out;
    depth.process({ti::test::read_gray(ti::test::tsukuba_view(3)),
                   ti::test::read_gray(ti::test::tsukuba_view(second)),
                   ti::test::read_gray(ti::test::tsukuba_view(third))},
                  ti::test::read_rgb(ti::test::tsukuba_view(3)), out);
    const ti::test::DisparityScore s = ti::test::score_tsukuba(out.depth_mm, truth);
    std::printf(
        "Tsukuba col3 with col%d/col%d: %.2f %% of %d known non-border pixels off by more "
        "than 1 px (goal <= 5 %%)\n",
        second, third, 100 * s.bad_rate(), s.known);
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(0);
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--calibration") {
      const ti::core::Rig calibration = ti::io::load_rig(argv[i + 1]);
      print_accuracy(nullptr, true);
      print_accuracy(&calibration, true);
      return 0;
    }
  print_accuracy();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
