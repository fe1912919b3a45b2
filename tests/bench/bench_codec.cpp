// Speed and compression of the cluster link's lossless codec (lib/codec/rgbd_rlez.h). Run from
// the project root:
//   build/tests/bench_codec --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// and quote the medians in docs/benchmarks.md.
//
// Goal: the encoder at 200 frames/s or more per 320x240 cluster on one core.
//
// Two data sets of 320x240 frames, rendered before timing starts, 4 frames (t = 1, 3, 5, 7 s) of
// each of the 12 studio clusters:
// - truth: the studio's ground truth (output=rgbd): depth of the performer, the room's colour
//   where there is no depth;
// - trinocular: titrinocular's output for the same frames (background learnt from 10 empty
//   frames): measured depth, black where there is none. This is what the link carries.
//
// - BM_Encode/S, BM_Decode/S: one frame of set S (0 = truth, 1 = trinocular) with the default
//   options, frames cycled. Counters: ratio = raw bytes (5 per pixel) / payload bytes over the
//   set; payload_bytes = mean payload per frame.
// - BM_EncodeOptions/S/strategy/level: the encoder at other options (strategy 0 = rle, 1 = lz77).
// - BM_ZlibOnly/S: the raw depth and colour through zlib (level 1) without run lengths or
//   prediction: what they buy.
#include <benchmark/benchmark.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <opencv2/core.hpp>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "stereo/trinocular.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"

namespace {

using ti::core::RgbdFrame;

struct DataSets {
  std::vector<RgbdFrame> sets[2];  // truth, trinocular
};

const DataSets& data() {
  static const DataSets d = [] {
    DataSets d;
    const ti::core::Rig rig = ti::studio::make_studio_rig();
    for (int c = 0; c < 12; ++c) {
      ti::studio::StudioSettings settings;
      settings.cluster = c;
      ti::studio::Studio studio(settings, rig);
      ti::stereo::TrinocularDepth depth(rig.clusters[std::size_t(c)]);
      RgbdFrame out;
      std::uint64_t key = 1;
      for (int i = 0; i < 10; ++i) {
        const auto im = studio.render_empty(i / 15.0, key++).images;
        depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
      }
      for (int i = 0; i < 4; ++i) {
        const double t = 1.0 + 2.0 * i;
        d.sets[0].push_back(studio.render(t, key, ti::studio::StudioOutput::kRgbd).truth);
        const auto im = studio.render(t, key++, ti::studio::StudioOutput::kCluster).images;
        depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
        d.sets[1].push_back({});
        d.sets[1].back().depth_mm = out.depth_mm.clone();
        d.sets[1].back().colour = out.colour.clone();
      }
    }
    return d;
  }();
  return d;
}

double raw_bytes(const RgbdFrame& f) {
  return 5.0 * f.width() * f.height();
}

void encode(benchmark::State& state, int set, const ti::codec::RgbdRlezOptions& options) {
  const std::vector<RgbdFrame>& frames = data().sets[set];
  ti::codec::RgbdRlezEncoder encoder(options);
  std::vector<std::uint8_t> payload;
  double raw = 0, coded = 0;
  for (const RgbdFrame& f : frames) {
    encoder.encode(f, payload);
    raw += raw_bytes(f);
    coded += double(payload.size());
  }
  std::size_t i = 0;
  for (auto _ : state) {
    encoder.encode(frames[i++ % frames.size()], payload);
    benchmark::DoNotOptimize(payload.data());
  }
  state.counters["ratio"] = raw / coded;
  state.counters["payload_bytes"] = coded / double(frames.size());
  state.SetItemsProcessed(state.iterations());
}

void BM_Encode(benchmark::State& state) {
  encode(state, int(state.range(0)), {});
}
BENCHMARK(BM_Encode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Decode(benchmark::State& state) {
  const std::vector<RgbdFrame>& frames = data().sets[state.range(0)];
  std::vector<std::vector<std::uint8_t>> payloads;
  double raw = 0, coded = 0;
  for (const RgbdFrame& f : frames) {
    payloads.push_back(ti::codec::encode_rgbd_rlez(f));
    raw += raw_bytes(f);
    coded += double(payloads.back().size());
  }
  ti::codec::RgbdRlezDecoder decoder;
  RgbdFrame out;
  std::size_t i = 0;
  for (auto _ : state) {
    decoder.decode(payloads[i++ % payloads.size()], 320, 240, out);
    benchmark::DoNotOptimize(out.depth_mm.data);
  }
  state.counters["ratio"] = raw / coded;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Decode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeOptions(benchmark::State& state) {
  encode(state, int(state.range(0)),
         {.level = int(state.range(2)),
          .strategy =
              state.range(1) ? ti::codec::RlezStrategy::kLz77 : ti::codec::RlezStrategy::kRle});
}
BENCHMARK(BM_EncodeOptions)
    ->ArgsProduct({{0, 1}, {1}, {1, 3, 6, 9}})
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ZlibOnly(benchmark::State& state) {
  const std::vector<RgbdFrame>& frames = data().sets[state.range(0)];
  std::vector<std::uint8_t> raw(5 * 320 * 240), out(compressBound(uLong(raw.size())));
  double raw_total = 0, coded = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const RgbdFrame& f = frames[i++ % frames.size()];
    std::memcpy(raw.data(), f.depth_mm.data, 2 * 320 * 240);
    std::memcpy(raw.data() + 2 * 320 * 240, f.colour.data, 3 * 320 * 240);
    uLongf n = uLongf(out.size());
    compress2(out.data(), &n, raw.data(), uLong(raw.size()), 1);
    raw_total += double(raw.size());
    coded += double(n);
  }
  state.counters["ratio"] = raw_total / coded;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ZlibOnly)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(0);
  const DataSets& d = data();
  for (int set = 0; set < 2; ++set) {
    double raw = 0, coded = 0, depth = 0, lowest = 1e9, highest = 0;
    for (const RgbdFrame& f : d.sets[set]) {
      const double n = double(ti::codec::encode_rgbd_rlez(f).size());
      raw += raw_bytes(f);
      coded += n;
      depth += f.valid_pixels();
      lowest = std::min(lowest, raw_bytes(f) / n);
      highest = std::max(highest, raw_bytes(f) / n);
    }
    std::printf(
        "%s: %zu frames, %.0f depth pixels and %.0f payload bytes per frame, ratio %.2f "
        "(frames from %.2f to %.2f)\n",
        set ? "trinocular" : "truth", d.sets[set].size(), depth / double(d.sets[set].size()),
        coded / double(d.sets[set].size()), raw / coded, lowest, highest);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
