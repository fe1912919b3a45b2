// Speed of rendering and of the quality measures (lib/render, lib/metrics). Run from the project
// root:
//   build/tests/bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// docs/benchmarks.md quotes the medians.
//
// Goal: 640x480 with 75,000 points at 100 frames/s or more on one core (tirender's work).
//
// - BM_Render/W: one view of 75,000 body samples of the studio performer (the tai-chi form at
//   4 s) at W x 3W/4 pixels, the point spacing estimated per frame as tirender does by default.
//   Counters: points drawn, the spacing estimate (mm), splat edge at the target (pixels).
// - BM_RenderTiled: the six tiled views at 960x480.
// - BM_RenderedQuality: rendered PSNR of a cloud against a copy moved 5 mm (12 renders at
//   640x480), the quality figure of the codec benchmark.
// - BM_CloudQuality: D1 / colour PSNR and nearest-neighbour distances of the same two clouds (two
//   k-d trees of 75,000 points, 150,000 queries).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "metrics/cloud_quality.h"
#include "metrics/rendered_quality.h"
#include "render/splat_renderer.h"
#include "studio/performer.h"
#include "studio/performer_skeleton.h"
#include "studio/studio.h"
#include "studio/surface_samples.h"

namespace {

const ti::core::PointCloud& body_cloud() {
  static const ti::core::PointCloud cloud = [] {
    const ti::studio::SharedBody body = ti::studio::shared_body(ti::studio::StudioSettings{}.body);
    const ti::studio::Performance performance = ti::studio::make_performance({}, *body.skeleton);
    const ti::studio::Performer performer(*body.skeleton, body.body, performance.motion);
    return ti::studio::sample_surface(performer.body(), performer.pose(4.0), 75000, 1);
  }();
  return cloud;
}

const ti::core::PointCloud& moved_cloud() {
  static const ti::core::PointCloud cloud = [] {
    ti::core::PointCloud c = body_cloud();
    for (std::size_t i = 0; i < c.size(); ++i)
      c.set_position(i, c.position(i) + Eigen::Vector3f(0.005f, 0, 0));
    return c;
  }();
  return cloud;
}

void BM_Render(benchmark::State& state) {
  ti::render::RenderSettings s;
  s.width = int(state.range(0));
  s.height = s.width * 3 / 4;
  ti::render::Image image;
  ti::render::RenderStats st;
  for (auto _ : state) {
    st = ti::render::render_cloud(body_cloud(), {}, s, image);
    benchmark::DoNotOptimize(image.rgb.data());
  }
  state.counters["drawn"] = double(st.drawn);
  state.counters["spacing_mm"] = 1e3 * st.spacing_m;
  state.counters["splat_px"] = st.splat_px_at_target;
}
BENCHMARK(BM_Render)->Arg(320)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);

void BM_RenderTiled(benchmark::State& state) {
  ti::render::RenderSettings s;
  s.width = 960;
  s.height = 480;
  ti::render::Image image;
  for (auto _ : state) {
    ti::render::render_tiled(body_cloud(), {}, s, image);
    benchmark::DoNotOptimize(image.rgb.data());
  }
}
BENCHMARK(BM_RenderTiled)->Unit(benchmark::kMillisecond);

void BM_RenderedQuality(benchmark::State& state) {
  ti::metrics::RenderedQuality q;
  for (auto _ : state)
    q = ti::metrics::rendered_quality(body_cloud(), moved_cloud());
  state.counters["psnr_db"] = q.psnr_db;
  state.counters["foreground_psnr_db"] = q.foreground_psnr_db;
}
BENCHMARK(BM_RenderedQuality)->Unit(benchmark::kMillisecond);

void BM_CloudQuality(benchmark::State& state) {
  ti::metrics::CloudQuality q;
  for (auto _ : state)
    q = ti::metrics::cloud_quality(body_cloud(), moved_cloud());
  state.counters["d1_psnr_db"] = q.d1_psnr_db;
  state.counters["mean_nn_mm"] = 1e3 * q.test_to_reference.mean_distance_m;
}
BENCHMARK(BM_CloudQuality)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
