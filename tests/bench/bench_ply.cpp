// Speed of PLY writing/reading and of the cloud buffer layout at the size of one fused frame of a
// person (75,000 points). Run:
//   build/tests/bench_ply --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and quote the medians (docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include "common/random_cloud.h"
#include "gst/cloud_layout.h"
#include "io/ply.h"

namespace {

constexpr std::size_t kPoints = 75000;

const ti::core::PointCloud& frame() {
  static const ti::core::PointCloud cloud = ti::test::random_cloud(kPoints, 3);
  return cloud;
}

void BM_WritePly(benchmark::State& state) {
  const auto format = static_cast<ti::io::PlyFormat>(state.range(0));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto out = ti::io::write_ply(frame(), {format, true, ""});
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetBytesProcessed(state.iterations() * bytes);
}

void BM_ReadPly(benchmark::State& state) {
  const auto format = static_cast<ti::io::PlyFormat>(state.range(0));
  const auto bytes = ti::io::write_ply(frame(), {format, true, ""});
  for (auto _ : state) {
    auto r = ti::io::read_ply(bytes, true);
    if (r.status != ti::io::PlyStatus::kComplete) {
      state.SkipWithError(r.error.c_str());
    }
    benchmark::DoNotOptimize(r.cloud.xyz().data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetBytesProcessed(state.iterations() * bytes.size());
}

void BM_CloudLayoutWriteAndParse(benchmark::State& state) {
  std::vector<std::uint8_t> bytes(ti::gst::cloud_layout_bytes(kPoints, true));
  for (auto _ : state) {
    ti::gst::write_cloud_layout(frame(), bytes);
    auto cloud = ti::gst::parse_cloud_layout(bytes, nullptr)->to_cloud();
    benchmark::DoNotOptimize(cloud.xyz().data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.SetBytesProcessed(state.iterations() * bytes.size());
}

}  // namespace

// 0 = ASCII, 1 = binary little-endian, 2 = binary big-endian (ti::io::PlyFormat).
BENCHMARK(BM_WritePly)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPly)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CloudLayoutWriteAndParse)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
