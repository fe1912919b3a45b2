// Speed of the synthetic studio. Run from the build directory's parent:
//   GST_PLUGIN_PATH=build/plugins build/tests/bench_studio --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true      (one line)
// and quote the medians (docs/benchmarks.md). Goals: one cluster (four 320x240 images plus
// ground truth) at 100 frames/s or more on one core; all 12 clusters at 10 frames/s or more on
// a 2-core machine.
//
// - BM_ClusterFrame/W: one cluster frame at W x 3W/4 in this thread: pose, skinning, lighting,
//   the four camera images and the reference camera's true depth.
// - BM_TruthFrame: the ground-truth RGBD output (output=rgbd).
// - BM_TwelveClusterPipeline: `12 x (tistudiosrc ! fakesink)` in one pipeline, each source in
//   its own streaming thread, as many cores as the machine has; the time from the moment every
//   source has delivered 5 frames to the moment all have delivered 35 (start-up excluded);
//   items = rig frames.
#include <benchmark/benchmark.h>
#include <gst/gst.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

#include "studio/studio.h"

namespace {

void BM_ClusterFrame(benchmark::State& state) {
  const int w = int(state.range(0));
  ti::studio::StudioSettings settings;
  settings.cluster = 0;
  ti::studio::Studio studio(settings,
                            ti::studio::make_studio_rig({.width = w, .height = w * 3 / 4}));
  std::uint64_t n = 0;
  for (auto _ : state) {
    const double t = double(n) / 15;
    auto f = studio.render(t, n++, ti::studio::StudioOutput::kCluster, true);
    benchmark::DoNotOptimize(f.images.gray[0].data);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("items/s = cluster frames/s");
}
BENCHMARK(BM_ClusterFrame)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

void BM_TruthFrame(benchmark::State& state) {
  ti::studio::Studio studio({}, ti::studio::make_studio_rig());
  std::uint64_t n = 0;
  for (auto _ : state) {
    auto f = studio.render(double(n) / 15, n, ti::studio::StudioOutput::kRgbd);
    ++n;
    benchmark::DoNotOptimize(f.truth.depth_mm.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TruthFrame)->Unit(benchmark::kMillisecond);

struct Counter {
  std::mutex mutex;
  int counts[12] = {};
  std::chrono::steady_clock::time_point first, last;
  bool have_first = false, have_last = false;
  int min() const {
    int m = counts[0];
    for (int c : counts)
      m = std::min(m, c);
    return m;
  }
};

struct ProbeData {
  Counter* counter;
  int index;
};

GstPadProbeReturn on_buffer(GstPad*, GstPadProbeInfo*, gpointer data) {
  auto* p = static_cast<ProbeData*>(data);
  std::lock_guard<std::mutex> lock(p->counter->mutex);
  p->counter->counts[p->index]++;
  const int m = p->counter->min();
  const auto now = std::chrono::steady_clock::now();
  if (m == 5 && !p->counter->have_first) {
    p->counter->first = now;
    p->counter->have_first = true;
  }
  if (m == 35 && !p->counter->have_last) {
    p->counter->last = now;
    p->counter->have_last = true;
  }
  return GST_PAD_PROBE_OK;
}

void BM_TwelveClusterPipeline(benchmark::State& state) {
  std::string launch;
  for (int i = 0; i < 12; ++i)
    launch += "tistudiosrc cluster=" + std::to_string(i) + " num-buffers=35 ! fakesink name=s" +
              std::to_string(i) + " sync=false ";
  for (auto _ : state) {
    GError* err = nullptr;
    GstElement* p = gst_parse_launch(launch.c_str(), &err);
    if (!p || err) {
      state.SkipWithError(err ? err->message : "cannot build the pipeline");
      return;
    }
    Counter counter;
    ProbeData data[12];
    for (int i = 0; i < 12; ++i) {
      data[i] = {&counter, i};
      GstElement* s = gst_bin_get_by_name(GST_BIN(p), ("s" + std::to_string(i)).c_str());
      GstPad* pad = gst_element_get_static_pad(s, "sink");
      gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, on_buffer, &data[i], nullptr);
      gst_object_unref(pad);
      gst_object_unref(s);
    }
    gst_element_set_state(p, GST_STATE_PLAYING);
    GstBus* bus = gst_element_get_bus(p);
    GstMessage* m = gst_bus_timed_pop_filtered(
        bus, GST_CLOCK_TIME_NONE, (GstMessageType)(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
    const bool error = GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR;
    gst_message_unref(m);
    gst_object_unref(bus);
    gst_element_set_state(p, GST_STATE_NULL);
    gst_object_unref(p);
    if (error || !counter.have_last) {
      state.SkipWithError("the pipeline failed");
      return;
    }
    state.SetIterationTime(std::chrono::duration<double>(counter.last - counter.first).count());
  }
  state.SetItemsProcessed(state.iterations() * 30);
  state.SetLabel("items/s = rig frames/s (12 clusters)");
}
BENCHMARK(BM_TwelveClusterPipeline)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
