// Speed of the skeleton codec (lib/codec/skel_codec.h) at 75,000 points: the encoder alone and
// with the tracker, at residual levels 0, 25 and 100, and the decoder. Run from the project
// root:
//   build/tests/bench_skel_speed --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// The frames: 30 frames of the studio's tai-chi form from 4 s as 75,000 body samples each, with
// their true poses. The coders go forwards then backwards through them (so the motion stays
// continuous) with one key frame at the start; each iteration codes (decodes) one delta frame.
// Wall time of one thread, as the goals are per core: encoder with tracking 60 frames/s or more
// (16.7 ms), decoder 300 frames/s or more (3.3 ms).
#include <benchmark/benchmark.h>

#include <vector>

#include "codec/skel_codec.h"
#include "common/tracking_sources.h"
#include "skeleton/tracker.h"
#include "studio/performer_skeleton.h"

namespace {

constexpr int kFrames = 30;
constexpr double kStart = 4.0;

const std::vector<ti::test::TrackingFrame>& frames() {
  static const std::vector<ti::test::TrackingFrame> f = [] {
    std::vector<ti::test::TrackingFrame> v;
    const auto performer = ti::test::make_performer({});
    const auto body = ti::test::body_source(*performer, 75000);
    for (int i = 0; i < kFrames; ++i)
      v.push_back(body(i, kStart + i / 15.0));
    return v;
  }();
  return f;
}

// Frame index after `i` going back and forth.
int next(int i, int& step) {
  if (i + step < 0 || i + step >= kFrames)
    step = -step;
  return i + step;
}

ti::codec::SkelEncoderOptions level(int residual_level) {
  ti::codec::SkelEncoderOptions o;
  o.residual_level = residual_level;
  return o;
}

void BM_Encode(benchmark::State& state) {
  const auto& f = frames();
  ti::codec::SkelEncoder encoder(ti::studio::performer_skeleton(), level(int(state.range(0))));
  std::vector<std::uint8_t> bytes;
  encoder.encode(f[0].cloud, f[0].truth.pose, true, bytes);
  int i = 0, step = 1;
  double total = 0, assign_ms = 0, resample_ms = 0, code_ms = 0;
  for (auto _ : state) {
    i = next(i, step);
    ti::codec::SkelEncodeStats s;
    encoder.encode(f[std::size_t(i)].cloud, f[std::size_t(i)].truth.pose, false, bytes, &s);
    total += double(bytes.size());
    assign_ms += s.assign_ms;
    resample_ms += s.resample_ms;
    code_ms += s.code_ms;
  }
  const double k = 1.0 / double(state.iterations());
  state.counters["bytes"] = total * k;
  state.counters["assign_ms"] = assign_ms * k;
  state.counters["resample_ms"] = resample_ms * k;
  state.counters["code_ms"] = code_ms * k;
}
BENCHMARK(BM_Encode)->Arg(0)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_TrackAndEncode(benchmark::State& state) {
  const auto& f = frames();
  ti::skeleton::ArticulatedTracker tracker(ti::studio::performer_skeleton());
  tracker.initialise(f[0].cloud, f[0].truth.pose, kStart);
  ti::codec::SkelEncoder encoder(tracker.skeleton(), level(int(state.range(0))));
  std::vector<std::uint8_t> bytes;
  encoder.encode(f[0].cloud, f[0].truth.pose, true, bytes);
  int i = 0, step = 1;
  double t = kStart;
  for (auto _ : state) {
    i = next(i, step);
    t += 1 / 15.0;
    const ti::skeleton::TrackResult r = tracker.track(f[std::size_t(i)].cloud, t);
    encoder.encode(f[std::size_t(i)].cloud, r.pose, false, bytes);
  }
}
BENCHMARK(BM_TrackAndEncode)->Arg(25)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_Decode(benchmark::State& state) {
  const auto& f = frames();
  // A recorded stream: the key frame and the delta frames there and back.
  ti::codec::SkelEncoder encoder(ti::studio::performer_skeleton(), level(int(state.range(0))));
  std::vector<std::vector<std::uint8_t>> stream(2 * kFrames);
  encoder.encode(f[0].cloud, f[0].truth.pose, true, stream[0]);
  int i = 0, step = 1;
  for (std::size_t k = 1; k < stream.size(); ++k) {
    i = next(i, step);
    encoder.encode(f[std::size_t(i)].cloud, f[std::size_t(i)].truth.pose, false, stream[k]);
  }
  ti::codec::SkelDecoderOptions o;
  o.upsample = int(state.range(1));
  ti::codec::SkelDecoder decoder(o);
  ti::codec::SkelDecodedFrame out;
  std::size_t k = 0;
  double points = 0, read_ms = 0, state_ms = 0, reconstruct_ms = 0;
  for (auto _ : state) {
    if (k == stream.size()) {
      // Back to the key frame, outside the timing.
      state.PauseTiming();
      decoder.decode(stream[0], out);
      k = 1;
      state.ResumeTiming();
    }
    if (k == 0)
      k = 1, state.PauseTiming(), decoder.decode(stream[0], out), state.ResumeTiming();
    decoder.decode(stream[k++], out);
    points += double(out.cloud.size());
    read_ms += out.read_ms;
    state_ms += out.state_ms;
    reconstruct_ms += out.reconstruct_ms;
  }
  const double per = 1.0 / double(state.iterations());
  state.counters["points"] = points * per;
  state.counters["read_ms"] = read_ms * per;
  state.counters["state_ms"] = state_ms * per;
  state.counters["reconstruct_ms"] = reconstruct_ms * per;
}
BENCHMARK(BM_Decode)->Args({0, 1})->Args({25, 1})->Args({25, 2})->Args({100, 2})->Unit(
    benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
