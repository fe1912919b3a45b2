// Speed and accuracy of cloud fusion (lib/fusion). Run from the project root:
//   build/tests/bench_fusion --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// It first prints the accuracy table (distance of the fused points to the true surface, from
// ground truth and from titrinocular depth), then times fusion; docs/benchmarks.md quotes the
// medians.
//
// Goal: 12 clusters at 320x240 fused at 100 frames/s or more on one core.
//
// - BM_Fuse12/V: the 12 clusters' ground-truth depth of one studio frame (8 frames cycled),
//   voxel size V mm (0 = no merge), the studio's crop box. Counters: points, the time per stage.
// - BM_Fuse12Stereo: the same from titrinocular's depth (noisier, fewer merges), with and without
//   statistical outlier removal (k = 8, 2 deviations; the project's grid search).
// - BM_OutliersPcl/BM_OutliersGrid: statistical outlier removal alone on one fused stereo cloud,
//   PCL's filter (k-d tree) against the project's (the same points kept).
// - BM_PclVoxelGrid: PCL's VoxelGrid filter on the same points at 4 mm, for comparison with the
//   project's sort-based merge (which is what BM_Fuse12 uses).
#include <benchmark/benchmark.h>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "common/studio_fusion.h"
#include "common/studio_views.h"
#include "fusion/fusion.h"
#include "metrics/surface_distance.h"
#include "stereo/trinocular.h"

namespace {

using ti::fusion::CropBox;
using ti::fusion::Fuser;
using ti::fusion::FusionSettings;

constexpr int kFrames = 8;

struct Recorded {
  std::unique_ptr<ti::test::StudioViews> studio;
  std::vector<std::vector<ti::core::RgbdFrame>> truth, stereo;
  std::vector<ti::studio::PosedBody> posed;
};

// Ground truth and titrinocular depth of kFrames studio frames, made once per process.
const Recorded& recorded() {
  static Recorded r = [] {
    Recorded rec;
    rec.studio = std::make_unique<ti::test::StudioViews>();
    auto& studio = *rec.studio;
    std::vector<ti::stereo::TrinocularDepth> depth;
    for (const auto& c : studio.rig.clusters)
      depth.emplace_back(c);
    std::uint64_t key = 1;
    ti::core::RgbdFrame scratch;
    for (int i = 0; i < depth[0].options().background.learn_frames; ++i, ++key)
      for (std::size_t c = 0; c < depth.size(); ++c) {
        const auto f = studio.studios[c]->render_empty(i / 15.0, key);
        depth[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                         scratch);
      }
    for (int i = 0; i < kFrames; ++i, ++key) {
      const double t = 1.0 + 2.7 * i;
      std::vector<ti::core::RgbdFrame> truth, stereo(depth.size());
      for (std::size_t c = 0; c < depth.size(); ++c) {
        auto f = studio.studios[c]->render(t, key, ti::studio::StudioOutput::kCluster, false);
        depth[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                         stereo[c]);
        truth.push_back(studio.studios[c]->render(t, key, ti::studio::StudioOutput::kRgbd).truth);
        if (c == 0)
          rec.posed.push_back(std::move(f.posed));
      }
      rec.truth.push_back(std::move(truth));
      rec.stereo.push_back(std::move(stereo));
    }
    return rec;
  }();
  return r;
}

FusionSettings studio_settings(double voxel_m, bool outliers = false) {
  FusionSettings s = ti::test::studio_fusion_settings(voxel_m);
  s.remove_outliers = outliers;
  return s;
}

void print_accuracy() {
  const Recorded& r = recorded();
  std::printf(
      "Distance of the fused points to the true surface (%d studio frames, 12 clusters "
      "at 320x240):\n",
      kFrames);
  std::printf("  %-34s %8s %9s %9s %9s %9s %8s\n", "input, settings", "points", "median", "mean",
              "95th", "max", ">1 cm");
  struct Row {
    const char* name;
    bool stereo;
    double voxel;
    bool outliers;
  };
  for (const Row& row : {Row{"ground truth, no merge", false, 0.0, false},
                         Row{"ground truth, voxel 4 mm", false, 0.004, false},
                         Row{"ground truth, voxel 6 mm", false, 0.006, false},
                         Row{"titrinocular, voxel 4 mm", true, 0.004, false},
                         Row{"titrinocular, 4 mm + outliers", true, 0.004, true},
                         Row{"titrinocular, voxel 8 mm", true, 0.008, false}}) {
    Fuser fuser(studio_settings(row.voxel, row.outliers));
    std::vector<double> d;
    std::size_t points = 0;
    for (int i = 0; i < kFrames; ++i) {
      const auto& frames = row.stereo ? r.stereo[i] : r.truth[i];
      ti::core::PointCloud cloud;
      fuser.fuse(r.studio->views(frames), cloud);
      points += cloud.size();
      const auto surface = r.studio->surface(r.posed[i]);
      for (std::size_t p = 0; p < cloud.size(); ++p)
        d.push_back(surface.distance(cloud.position(p)));
    }
    const auto s = ti::metrics::summarise_distances(d);
    std::printf("  %-34s %8zu %6.2f mm %6.2f mm %6.2f mm %6.1f mm %7.2f%%\n", row.name,
                points / kFrames, s.median_m * 1e3, s.mean_m * 1e3, s.p95_m * 1e3, s.max_m * 1e3,
                100.0 * double(s.above_1cm) / double(std::max<std::size_t>(1, s.count)));
  }
  std::fflush(stdout);
}

void fuse_loop(benchmark::State& state, bool stereo, const FusionSettings& settings) {
  const Recorded& r = recorded();
  Fuser fuser(settings);
  ti::core::PointCloud cloud;
  ti::fusion::FusionStats st;
  double bp = 0, merge = 0, outliers = 0, points = 0;
  int i = 0;
  for (auto _ : state) {
    const auto& frames = stereo ? r.stereo[i % kFrames] : r.truth[i % kFrames];
    fuser.fuse(r.studio->views(frames), cloud, &st);
    benchmark::DoNotOptimize(cloud.xyz().data());
    bp += st.back_projection_ms;
    merge += st.merge_ms;
    outliers += st.outlier_ms;
    points += double(st.points);
    ++i;
  }
  const double n = double(std::max(1, i));
  state.counters["points"] = points / n;
  state.counters["backproject_ms"] = bp / n;
  state.counters["merge_ms"] = merge / n;
  state.counters["outliers_ms"] = outliers / n;
  state.counters["fps"] = benchmark::Counter(double(i), benchmark::Counter::kIsRate);
}

void BM_Fuse12(benchmark::State& state) {
  fuse_loop(state, false, studio_settings(state.range(0) * 1e-3));
}
BENCHMARK(BM_Fuse12)->Arg(4)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_Fuse12Stereo(benchmark::State& state) {
  fuse_loop(state, true, studio_settings(0.004, state.range(0) != 0));
}
BENCHMARK(BM_Fuse12Stereo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

const ti::core::PointCloud& stereo_cloud() {
  static const ti::core::PointCloud cloud = [] {
    Fuser fuser(studio_settings(0.004));
    ti::core::PointCloud c;
    fuser.fuse(recorded().studio->views(recorded().stereo[0]), c);
    return c;
  }();
  return cloud;
}

void BM_OutliersPcl(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(ti::fusion::statistical_inliers_pcl(stereo_cloud(), {8, 2.0}));
  state.counters["points"] = double(stereo_cloud().size());
}
BENCHMARK(BM_OutliersPcl)->Unit(benchmark::kMillisecond);

void BM_OutliersGrid(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(ti::fusion::statistical_inliers(stereo_cloud(), {8, 2.0}));
  state.counters["points"] = double(stereo_cloud().size());
}
BENCHMARK(BM_OutliersGrid)->Unit(benchmark::kMillisecond);

void BM_PclVoxelGrid(benchmark::State& state) {
  const Recorded& r = recorded();
  // The same back-projected points as BM_Fuse12 merges.
  Fuser all(studio_settings(0.0));
  ti::core::PointCloud points;
  all.fuse(r.studio->views(r.truth[0]), points);
  auto in = std::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  in->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    auto& p = (*in)[i];
    const Eigen::Vector3f q = points.position(i);
    p.x = q.x();
    p.y = q.y();
    p.z = q.z();
    const auto c = points.colour(i);
    p.r = c.r;
    p.g = c.g;
    p.b = c.b;
  }
  pcl::PointCloud<pcl::PointXYZRGB> out;
  pcl::VoxelGrid<pcl::PointXYZRGB> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(0.004f, 0.004f, 0.004f);
  for (auto _ : state) {
    grid.filter(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points_in"] = double(in->size());
  state.counters["points"] = double(out.size());
}
BENCHMARK(BM_PclVoxelGrid)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  print_accuracy();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
