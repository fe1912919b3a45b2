// Codec and transport latency, and recovery from packet loss, on this machine: the issue's
// targets are at most 50 ms from the encoder's input to the decoder's output, and a correct
// picture again within 300 ms at 5 % packet loss.
//
// The studio's performer (true depth, 12 clusters, 320x240) is fused once into memory; then, for
// each jitter-buffer latency and loss rate asked for, the clouds are played live at 15 frames/s
// into tiskelenc -> rtptiskelpay -> rtprtxsend -> rtpbin -> UDP on 127.0.0.1 -> the main job's
// receiver (lib/gst/rtp_receiver.h: rtpbin, retransmission, jitter buffer) -> rtptiskeldepay ->
// tiskeldec, all in this process. The latency of a frame is the time from its arrival at
// tiskelenc's sink pad (tracking and coding included) to its departure from tiskeldec; a freeze is
// the longest run of frames that never came out, in time at 15 frames/s.
//
// Each case runs on the link in the clear and protected with SRTP and SRTCP (tisrtpenc and
// tisrtpdec with a fresh key, AES_CM_128_HMAC_SHA1_80 unless --suite says otherwise), the runs of
// the two alternating, so that the machine's changing load falls on both alike.
//
// Run from the build directory's parent and quote the medians over the runs:
//   GST_PLUGIN_PATH=build/plugins build/tests/bench_site_latency [--frames 90] [--runs 3]
//       [--latency 10,40,150] [--loss 0,0.05] [--links clear,srtp] [--suite SUITE]
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <stdlib.h>
#include <unistd.h>

#include "core/error.h"
#include "gst/rtp_receiver.h"
#include "gst/srtp_link.h"
#include "secure/master_key.h"

namespace {

constexpr int kRate = 15;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::vector<double> numbers(const std::string& list) {
  std::vector<double> out;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ','))
    out.push_back(std::atof(item.c_str()));
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
}

// The fused clouds of `frames` studio frames, with their pose metas.
std::vector<GstSample*> studio_clouds(int frames) {
  std::string launch = "tifuse name=f ! appsink name=out sync=false";
  for (int i = 0; i < 12; ++i)
    launch += " tistudiosrc cluster=" + std::to_string(i) +
              " output=rgbd num-buffers=" + std::to_string(frames) +
              " ! video/x-ti-rgbd,width=320,height=240 ! queue ! f.sink_" + std::to_string(i);
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(launch.c_str(), &err);
  if (!p || err) {
    std::fprintf(stderr, "bench_site_latency: %s\n", err ? err->message : "no pipeline");
    std::exit(1);
  }
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "out");
  gst_element_set_state(p, GST_STATE_PLAYING);
  std::vector<GstSample*> out;
  while (GstSample* s = gst_app_sink_pull_sample(GST_APP_SINK(sink)))
    out.push_back(s);
  gst_object_unref(sink);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  return out;
}

struct Run {
  int decoded = 0;
  std::vector<double> latency_ms;
  double freeze_ms = 0;
};

struct Times {
  std::mutex lock;
  std::map<guint64, std::int64_t> in_ns, out_ns;
};

GstPadProbeReturn on_encoder_in(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* t = static_cast<Times*>(data);
  std::lock_guard<std::mutex> g(t->lock);
  t->in_ns[GST_BUFFER_OFFSET(GST_PAD_PROBE_INFO_BUFFER(info))] = now_ns();
  return GST_PAD_PROBE_OK;
}

GstFlowReturn on_decoded(GstAppSink* sink, gpointer data) {
  auto* t = static_cast<Times*>(data);
  GstSample* s = gst_app_sink_pull_sample(sink);
  if (!s)
    return GST_FLOW_EOS;
  const std::int64_t now = now_ns();
  {
    std::lock_guard<std::mutex> g(t->lock);
    t->out_ns[GST_BUFFER_OFFSET(gst_sample_get_buffer(s))] = now;
  }
  gst_sample_unref(s);
  return GST_FLOW_OK;
}

Run run_once(const std::vector<GstSample*>& clouds, int latency_ms, double loss, int port,
             const ti::gst::SrtpLink& link) {
  const std::string p = std::to_string(port);
  using ti::gst::srtp_protect_step;
  const std::string launch =
      "appsrc name=src is-live=true format=time ! tiskelenc name=enc ! rtptiskelpay ! "
      "rtprtxsend max-size-packets=1000 max-size-time=2000 "
      "payload-type-map=\"application/x-rtp-pt-map,96=(uint)97\" ! rbs.send_rtp_sink_0 "
      "rtpbin name=rbs rtp-profile=avpf rbs.send_rtp_src_0 ! " +
      srtp_protect_step(link, "srtp-out") +
      "udpsink host=127.0.0.1 sync=false async=false port=" + p + " rbs.send_rtcp_src_0 ! " +
      srtp_protect_step(link, "srtcp-out") +
      "udpsink host=127.0.0.1 sync=false async=false port=" + std::to_string(port + 1) +
      " udpsrc port=" + std::to_string(port + 5) + " caps=" + ti::gst::rtp_media_type(link, true) +
      " ! " + ti::gst::srtp_unprotect_step(link, "srtcp-in") +
      "rbs.recv_rtcp_sink_0 rtptiskeldepay name=depay ! tiskeldec ! appsink name=out "
      "async=false sync=false";
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(launch.c_str(), &err);
  ti::gst::RtpReceiverSettings settings;
  settings.port = port;
  settings.latency_ms = latency_ms;
  settings.drop_probability = loss;
  settings.link = link;
  std::string error;
  GstElement* receiver = ti::gst::make_rtp_receiver(settings, error);
  if (!pipeline || err || !receiver) {
    std::fprintf(stderr, "bench_site_latency: %s\n", err ? err->message : error.c_str());
    std::exit(1);
  }
  gst_bin_add(GST_BIN(pipeline), receiver);
  GstElement* depay = gst_bin_get_by_name(GST_BIN(pipeline), "depay");
  if (!gst_element_link(receiver, depay)) {
    std::fprintf(stderr, "bench_site_latency: cannot link the receiver\n");
    std::exit(1);
  }
  gst_object_unref(depay);

  Times times;
  GstElement* enc = gst_bin_get_by_name(GST_BIN(pipeline), "enc");
  GstPad* pad = gst_element_get_static_pad(enc, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, on_encoder_in, &times, nullptr);
  gst_object_unref(pad);
  gst_object_unref(enc);
  GstElement* out = gst_bin_get_by_name(GST_BIN(pipeline), "out");
  GstAppSinkCallbacks callbacks = {};
  callbacks.new_sample = on_decoded;
  gst_app_sink_set_callbacks(GST_APP_SINK(out), &callbacks, &times, nullptr);
  gst_object_unref(out);
  auto* src = GST_APP_SRC(gst_bin_get_by_name(GST_BIN(pipeline), "src"));
  gst_app_src_set_caps(src, gst_sample_get_caps(clouds.front()));
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  gst_element_get_state(pipeline, nullptr, nullptr, 5 * GST_SECOND);

  // Live at 15 frames/s, each cloud timestamped with the running time it is pushed at.
  GstClock* clock = gst_element_get_clock(pipeline);
  const GstClockTime base = gst_element_get_base_time(pipeline);
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < clouds.size(); ++k) {
    std::this_thread::sleep_until(start + std::chrono::microseconds(1'000'000 * k / kRate));
    GstBuffer* b = gst_buffer_copy(gst_sample_get_buffer(clouds[k]));
    GST_BUFFER_PTS(b) = gst_clock_get_time(clock) - base;
    GST_BUFFER_DURATION(b) = GST_SECOND / kRate;
    GST_BUFFER_OFFSET(b) = k;
    gst_app_src_push_buffer(src, b);
  }
  // Whatever is still on its way: until every frame is out, or a second without one.
  std::size_t seen = 0;
  for (int quiet = 0; quiet < 10; ++quiet) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::lock_guard<std::mutex> g(times.lock);
    if (times.out_ns.size() == clouds.size())
      break;
    if (times.out_ns.size() != seen)
      quiet = 0;
    seen = times.out_ns.size();
  }
  gst_object_unref(clock);
  GstBus* bus = gst_element_get_bus(pipeline);
  while (GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
    GError* e = nullptr;
    gst_message_parse_error(m, &e, nullptr);
    std::fprintf(stderr, "bench_site_latency: error from %s: %s\n", GST_OBJECT_NAME(m->src),
                 e->message);
    g_error_free(e);
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(pipeline);

  Run r;
  r.decoded = int(times.out_ns.size());
  std::int64_t last = -1;
  std::int64_t gap = 0;
  for (const auto& [n, t] : times.out_ns) {
    gap = std::max(gap, std::int64_t(n) - last - 1);
    last = std::int64_t(n);
    auto in = times.in_ns.find(n);
    if (in != times.in_ns.end())
      r.latency_ms.push_back(double(t - in->second) / 1e6);
  }
  gap = std::max(gap, std::int64_t(clouds.size()) - last - 1);
  r.freeze_ms = 1e3 * double(gap) / kRate;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  int frames = 90, runs = 3;
  std::vector<double> latencies = {10, 40, 150}, losses = {0, 0.05};
  std::string links = "clear,srtp", suite = "aes-cm-128-hmac-sha1-80";
  bool bad = argc % 2 == 0;
  for (int i = 1; i + 1 < argc && !bad; i += 2) {
    const std::string a = argv[i];
    if (a == "--frames")
      frames = std::atoi(argv[i + 1]);
    else if (a == "--runs")
      runs = std::atoi(argv[i + 1]);
    else if (a == "--latency")
      latencies = numbers(argv[i + 1]);
    else if (a == "--loss")
      losses = numbers(argv[i + 1]);
    else if (a == "--links")
      links = argv[i + 1];
    else if (a == "--suite")
      suite = argv[i + 1];
    else
      bad = true;
  }
  const bool clear = links.find("clear") != std::string::npos;
  const bool srtp = links.find("srtp") != std::string::npos;
  const auto srtp_suite = ti::secure::suite_from_name(suite);
  if (bad || frames < 2 || runs < 1 || latencies.empty() || losses.empty() || !(clear || srtp) ||
      !srtp_suite) {
    std::fprintf(stderr,
                 "usage: bench_site_latency [--frames N] [--runs R] [--latency MS,MS,...] "
                 "[--loss F,F,...] [--links clear,srtp] [--suite aes-cm-128-hmac-sha1-80|"
                 "aes-256-cm-hmac-sha1-80|aead-aes-128-gcm|aead-aes-256-gcm]\n");
    return 2;
  }
  // The SRTP runs' key: a fresh one in a directory of this process's own.
  std::vector<ti::gst::SrtpLink> modes;
  if (clear)
    modes.push_back({});
  char dir_template[] = "/tmp/ti-bench-key-XXXXXX";
  std::string key_file;
  if (srtp) {
    const char* dir = mkdtemp(dir_template);
    key_file = std::string(dir ? dir : "") + "/site.key";
    try {
      if (!dir)
        throw ti::core::Error("cannot make a directory for the key");
      ti::secure::write_key_file(key_file, ti::secure::random_key(*srtp_suite), *srtp_suite);
    } catch (const ti::core::Error& e) {
      std::fprintf(stderr, "bench_site_latency: %s\n", e.what());
      return 1;
    }
    modes.push_back({key_file, suite});
  }
  const std::vector<GstSample*> clouds = studio_clouds(frames);
  if (clouds.size() != std::size_t(frames)) {
    std::fprintf(stderr, "bench_site_latency: the studio gave %zu of %d clouds\n", clouds.size(),
                 frames);
    return 1;
  }
  std::printf(
      "%d frames of the studio (true depth, 12 clusters at 320x240) at %d frames/s, %d "
      "runs each; medians over the runs\n",
      frames, kRate, runs);
  int port = 25000;
  for (double loss : losses)
    for (double latency : latencies) {
      struct Figures {
        std::vector<double> median, p95, max, freeze, decoded;
      };
      std::vector<Figures> figures(modes.size());
      for (int r = 0; r < runs; ++r)
        for (std::size_t m = 0; m < modes.size(); ++m, port += 20) {
          const Run run = run_once(clouds, int(latency), loss, port, modes[m]);
          Figures& f = figures[m];
          f.median.push_back(quantile(run.latency_ms, 0.5));
          f.p95.push_back(quantile(run.latency_ms, 0.95));
          f.max.push_back(quantile(run.latency_ms, 1.0));
          f.freeze.push_back(run.freeze_ms);
          f.decoded.push_back(run.decoded);
        }
      for (std::size_t m = 0; m < modes.size(); ++m) {
        const Figures& f = figures[m];
        std::printf(
            "  %-5s jitter buffer %4.0f ms, loss %4.1f %%: decoded %3.0f of %d, latency median "
            "%5.1f ms, 95th percentile %5.1f ms, max %5.1f ms; longest freeze %4.0f ms "
            "(worst run %4.0f ms)\n",
            modes[m].secure() ? "srtp" : "clear", latency, loss * 100, quantile(f.decoded, 0.5),
            frames, quantile(f.median, 0.5), quantile(f.p95, 0.5), quantile(f.max, 0.5),
            quantile(f.freeze, 0.5), quantile(f.freeze, 1.0));
      }
      std::fflush(stdout);
    }
  for (GstSample* s : clouds)
    gst_sample_unref(s);
  if (!key_file.empty()) {
    std::remove(key_file.c_str());
    rmdir(dir_template);
  }
  return 0;
}
