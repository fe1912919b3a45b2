// ti-serve: one site's skeleton stream to many viewers at once (ti-serve.h, docs/serving.md).
//
// Usage: ti-serve [--rtsp-port 8554] [--http-port 8080] [--address 127.0.0.1] [--frames N]
//                 [--replay FILE] [--web-root DIR] [--stereo] [--width W] [--residual-level L]
//                 [--key-interval K] [--bitrate KBPS] [--quiet]
// The stream is at rtsp://ADDRESS:RTSP-PORT/site and the viewer page at http://ADDRESS:HTTP-PORT/.
// It finds the build's plugin by itself when GST_PLUGIN_PATH does not name it.
#include <gio/gio.h>
#include <glib-unix.h>
#include <gst/app/gstappsink.h>
#include <gst/video/video.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>

#include "gst/scoped_map.h"
#include "ti-serve.h"

#ifndef TI_WEB_ROOT
#define TI_WEB_ROOT "web"
#endif
#ifndef TI_PLUGIN_DIR
#define TI_PLUGIN_DIR "plugins"
#endif

namespace ti::serve {
namespace {

void usage(FILE* f) {
  std::fputs(
      "Usage: ti-serve [options]\n"
      "Serves a site's skeleton stream to many viewers: RTSP at rtsp://ADDRESS:RTSP-PORT/site\n"
      "(rtspsrc ! rtptiskeldepay ! tiskeldec) and a 3-D viewer page at http://ADDRESS:HTTP-PORT/.\n"
      "  --rtsp-port P       RTSP port (default 8554)\n"
      "  --http-port P       web page and WebSocket stream port (default 8080; 0: none)\n"
      "  --address A         where both listen (default 127.0.0.1; 0.0.0.0 for every interface:\n"
      "                      viewers are served in the clear, docs/security.md)\n"
      "  --frames N          stop after N frames (default 0: until interrupted)\n"
      "  --replay FILE       serve a recording (TI_RECORD of site-receiver.sh: gdppay of\n"
      "                      the coded frames) at its own pace from its first key frame,\n"
      "                      looping; it starts when the first viewer joins\n"
      "  --web-root DIR      the page's files (default " TI_WEB_ROOT
      ")\n"
      "  --stereo            the live site computes depth with titrinocular (slow) instead of\n"
      "                      taking the studio's true depth\n"
      "  --width W           the live site's image width (default 320)\n"
      "  --residual-level L  the encoder's residual level, 0..100 (default 25)\n"
      "  --key-interval K    a key frame every K frames (default 15)\n"
      "  --bitrate KBPS      hold the stream at this rate (default 0: off)\n"
      "  --quiet             no statistics every second\n",
      f);
}

bool parse_long(const char* s, long lo, long hi, long& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (!s[0] || *end || v < lo || v > hi)
    return false;
  out = v;
  return true;
}

// Returns 0 to go on, else the exit code.
int parse(int argc, char** argv, Options& o) {
  o.web_root = TI_WEB_ROOT;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage(stdout);
      return -1;
    }
    if (a == "--stereo") {
      o.stereo = true;
      continue;
    }
    if (a == "--quiet") {
      o.quiet = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "ti-serve: %s needs a value (--help lists the options)\n", a.c_str());
      return 2;
    }
    const char* v = argv[++i];
    long n = 0;
    bool ok = true;
    if (a == "--rtsp-port")
      ok = parse_long(v, 1, 65535, n), o.rtsp_port = int(n);
    else if (a == "--http-port")
      ok = parse_long(v, 0, 65535, n), o.http_port = int(n);
    else if (a == "--frames")
      ok = parse_long(v, 0, 1L << 40, n), o.frames = n;
    else if (a == "--width")
      ok = parse_long(v, 64, 1280, n) && n % 4 == 0, o.width = int(n);
    else if (a == "--residual-level")
      ok = parse_long(v, 0, 100, n), o.residual_level = int(n);
    else if (a == "--key-interval")
      ok = parse_long(v, 1, 100000, n), o.key_interval = int(n);
    else if (a == "--bitrate")
      ok = parse_long(v, 0, 1000000, n), o.bitrate_kbps = int(n);
    else if (a == "--address")
      o.address = v;
    else if (a == "--replay")
      o.replay = v;
    else if (a == "--web-root")
      o.web_root = v;
    else {
      std::fprintf(stderr, "ti-serve: unknown option %s (--help lists them)\n", a.c_str());
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "ti-serve: bad value for %s: '%s'\n", a.c_str(), v);
      return 2;
    }
  }
  if (o.rtsp_port == o.http_port) {
    std::fprintf(stderr, "ti-serve: --rtsp-port and --http-port must differ\n");
    return 2;
  }
  return 0;
}

codec::SharedFrame frame_of(GstBuffer* buffer) {
  const gst::ScopedBufferMap map(buffer);
  if (!map.ok())
    return nullptr;
  return std::make_shared<const std::vector<std::uint8_t>>(map.bytes().begin(), map.bytes().end());
}

// The live site: the studio's twelve clusters fused and coded, each frame to the hub.
class LiveSource {
 public:
  LiveSource(const Options& o, std::shared_ptr<FrameHub>& hub, GMainLoop* loop)
      : options_(o), loop_(loop) {
    hub = std::make_shared<FrameHub>(nullptr);  // asks the encoder once there is one
    hub_ = hub;
  }
  ~LiveSource() {
    // The servers' threads may still ask for key frames (the hub outlives the source).
    hub_->set_key_frame_asker(nullptr);
    if (pipeline_) {
      gst_element_set_state(pipeline_, GST_STATE_NULL);
      gst_object_unref(enc_);
      gst_object_unref(pipeline_);
    }
  }

  bool start(std::string& error) {
    const Options& o = options_;
    const int empty = o.stereo ? 10 : 0;
    const long buffers = o.frames > 0 ? o.frames + empty : -1;
    std::string launch =
        "tifuse name=fuse ! tiskelenc name=enc post-messages=false residual-level=" +
        std::to_string(o.residual_level) + " key-frame-interval=" + std::to_string(o.key_interval) +
        " bitrate=" + std::to_string(o.bitrate_kbps) +
        " ! appsink name=frames sync=false emit-signals=true";
    for (int i = 0; i < 12; ++i) {
      const std::string n = std::to_string(i);
      launch += " tistudiosrc is-live=true cluster=" + n +
                " num-buffers=" + std::to_string(buffers) +
                " empty-frames=" + std::to_string(empty);
      launch += o.stereo ? " ! video/x-ti-cluster" : " output=rgbd ! video/x-ti-rgbd";
      launch += ",width=" + std::to_string(o.width) + ",height=" + std::to_string(o.width * 3 / 4);
      if (o.stereo)
        launch += " ! titrinocular learn-frames=" + std::to_string(empty);
      launch += " ! queue ! fuse.sink_" + n;
    }
    GError* err = nullptr;
    pipeline_ = gst_parse_launch_full(launch.c_str(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &err);
    if (!pipeline_) {
      error = std::string("cannot make the live site: ") + (err ? err->message : "?");
      g_clear_error(&err);
      return false;
    }
    enc_ = gst_bin_get_by_name(GST_BIN(pipeline_), "enc");
    // An upstream force-key-unit event at the encoder's source pad, as a depayloader sends; the
    // request holds its own reference to the pad.
    std::shared_ptr<GstPad> pad(gst_element_get_static_pad(enc_, "src"),
                                [](GstPad* p) { gst_object_unref(p); });
    hub_->set_key_frame_asker([pad] {
      gst_pad_send_event(pad.get(),
                         gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 0));
    });
    GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline_), "frames");
    g_signal_connect(sink, "new-sample", G_CALLBACK(on_sample), this);
    gst_object_unref(sink);
    GstBus* bus = gst_element_get_bus(pipeline_);
    gst_bus_add_watch(bus, on_bus, this);
    gst_object_unref(bus);
    if (gst_element_set_state(pipeline_, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
      error = "the live site does not start";
      return false;
    }
    return true;
  }

 private:
  static GstFlowReturn on_sample(GstAppSink* sink, gpointer data) {
    auto* self = static_cast<LiveSource*>(data);
    GstSample* sample = gst_app_sink_pull_sample(sink);
    if (!sample)
      return GST_FLOW_EOS;
    std::string error;
    if (codec::SharedFrame f = frame_of(gst_sample_get_buffer(sample)))
      if (!self->hub_->publish(std::move(f), &error))
        std::fprintf(stderr, "ti-serve: the encoder's output is dropped: %s\n", error.c_str());
    gst_sample_unref(sample);
    return GST_FLOW_OK;
  }
  static gboolean on_bus(GstBus*, GstMessage* msg, gpointer data) {
    auto* self = static_cast<LiveSource*>(data);
    switch (GST_MESSAGE_TYPE(msg)) {
      case GST_MESSAGE_EOS:
        std::fprintf(stderr, "ti-serve: the live site ended\n");
        self->hub_->end();
        g_timeout_add(
            1000,
            [](gpointer l) {
              return g_main_loop_quit(static_cast<GMainLoop*>(l)), G_SOURCE_REMOVE;
            },
            self->loop_);
        return G_SOURCE_REMOVE;
      case GST_MESSAGE_ERROR: {
        GError* err = nullptr;
        gst_message_parse_error(msg, &err, nullptr);
        std::fprintf(stderr, "ti-serve: error from %s: %s\n", GST_OBJECT_NAME(msg->src),
                     err->message);
        g_clear_error(&err);
        self->failed = true;
        self->hub_->end();
        g_main_loop_quit(self->loop_);
        return G_SOURCE_REMOVE;
      }
      default:
        return G_SOURCE_CONTINUE;
    }
  }

  Options options_;
  GMainLoop* loop_;
  std::shared_ptr<FrameHub> hub_;
  GstElement* pipeline_ = nullptr;
  GstElement* enc_ = nullptr;

 public:
  bool failed = false;
};

struct Recorded {
  codec::SharedFrame frame;
  GstClockTime pts;
  codec::SkelFrameType type;
};

// A recording: read whole at start (gdpdepay of the coded frames), then played to the hub at the
// pace of its timestamps (15 frames/s where it has none), from its first key frame, looping.
class ReplaySource {
 public:
  ReplaySource(const Options& o, std::shared_ptr<FrameHub>& hub, GMainLoop* loop)
      : options_(o), loop_(loop) {
    hub = std::make_shared<FrameHub>(nullptr);
    hub_ = hub;
  }
  ~ReplaySource() {
    {
      std::lock_guard<std::mutex> g(lock_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable())
      thread_.join();
  }

  bool start(std::string& error) {
    if (!load(error))
      return false;
    thread_ = std::thread([this] { play(); });
    return true;
  }

 private:
  bool load(std::string& error) {
    const std::string& file = options_.replay;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      error = "no recording at " + file;
      return false;
    }
    GError* perr = nullptr;
    GstElement* p =
        gst_parse_launch("filesrc name=src ! gdpdepay ! appsink name=frames sync=false", &perr);
    if (!p) {
      error = std::string("cannot read recordings: ") + (perr ? perr->message : "?");
      g_clear_error(&perr);
      return false;
    }
    g_clear_error(&perr);
    GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
    g_object_set(src, "location", file.c_str(), nullptr);
    gst_object_unref(src);
    GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "frames");
    gst_element_set_state(p, GST_STATE_PLAYING);
    while (GstSample* sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 10 * GST_SECOND)) {
      GstBuffer* b = gst_sample_get_buffer(sample);
      codec::SharedFrame f = b ? frame_of(b) : nullptr;
      if (!f) {
        gst_sample_unref(sample);
        continue;
      }
      try {
        const auto type = codec::parse_frame_header(*f).type;
        frames_.push_back({std::move(f), GST_BUFFER_PTS(b), type});
      } catch (const std::exception& ex) {
        std::fprintf(stderr, "ti-serve: %s: frame %zu is left out: %s\n", file.c_str(),
                     frames_.size(), ex.what());
      }
      gst_sample_unref(sample);
    }
    const bool whole = gst_app_sink_is_eos(GST_APP_SINK(sink));
    GstBus* bus = gst_element_get_bus(p);
    GstMessage* msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
    if (msg) {
      GError* err = nullptr;
      gst_message_parse_error(msg, &err, nullptr);
      error = file + ": " + err->message;
      g_clear_error(&err);
      gst_message_unref(msg);
    }
    gst_object_unref(bus);
    gst_element_set_state(p, GST_STATE_NULL);
    gst_object_unref(sink);
    gst_object_unref(p);
    if (error.empty() && !whole)
      error = file + ": reading it stalled after " + std::to_string(frames_.size()) + " frames";
    if (!error.empty())
      return false;
    for (std::size_t i = 0; i < frames_.size(); ++i)
      if (frames_[i].type == codec::SkelFrameType::kKey) {
        // Loops start at the config frame before the first key frame when there is one.
        first_ = i > 0 && frames_[i - 1].type == codec::SkelFrameType::kConfig ? i - 1 : i;
        std::fprintf(stderr, "ti-serve: %s: %zu frames, played from frame %zu\n", file.c_str(),
                     frames_.size(), first_);
        return true;
      }
    error = file + ": no key frame in " + std::to_string(frames_.size()) + " frames";
    return false;
  }

  void play() {
    using Clock = std::chrono::steady_clock;
    // A recording starts for its first viewer, who thus sees it from its beginning.
    while (hub_->viewers() == 0) {
      std::unique_lock<std::mutex> g(lock_);
      if (wake_.wait_for(g, std::chrono::milliseconds(20), [this] { return stop_; }))
        return;
    }
    std::fprintf(stderr, "ti-serve: playing the recording\n");
    const auto frame_gap = std::chrono::nanoseconds(GST_SECOND / 15);
    auto due = Clock::now();
    long sent = 0;
    bool started = false;  // a frame went out: the next one is a gap later, over loops too
    while (true) {
      GstClockTime prev = GST_CLOCK_TIME_NONE;
      for (std::size_t i = first_; i < frames_.size(); ++i) {
        const Recorded& r = frames_[i];
        if (r.type != codec::SkelFrameType::kConfig) {
          // The recording's own spacing, within reason; 1/15 s where it has no timestamps.
          auto gap = frame_gap;
          if (GST_CLOCK_TIME_IS_VALID(prev) && GST_CLOCK_TIME_IS_VALID(r.pts) && r.pts > prev &&
              r.pts - prev < 2 * GST_SECOND)
            gap = std::chrono::nanoseconds(r.pts - prev);
          if (started)
            due += gap;
          started = true;
          prev = r.pts;
          std::unique_lock<std::mutex> g(lock_);
          if (wake_.wait_until(g, due, [this] { return stop_; }))
            return;
        }
        hub_->publish(r.frame);
        if (r.type != codec::SkelFrameType::kConfig && options_.frames > 0 &&
            ++sent >= options_.frames) {
          finish();
          return;
        }
      }
    }
  }

  void finish() {
    std::fprintf(stderr, "ti-serve: %ld frames sent\n", options_.frames);
    hub_->end();
    g_timeout_add(
        1000,
        [](gpointer l) { return g_main_loop_quit(static_cast<GMainLoop*>(l)), G_SOURCE_REMOVE; },
        loop_);
  }

  Options options_;
  GMainLoop* loop_;
  std::shared_ptr<FrameHub> hub_;
  std::vector<Recorded> frames_;
  std::size_t first_ = 0;
  std::thread thread_;
  std::mutex lock_;
  std::condition_variable wake_;
  bool stop_ = false;
};

struct Report {
  std::shared_ptr<FrameHub> hub;
  codec::FrameHubStats last;
  gint64 last_us = g_get_monotonic_time();
};

gboolean print_stats(gpointer data) {
  auto* r = static_cast<Report*>(data);
  const codec::FrameHubStats s = r->hub->stats();
  const gint64 now = g_get_monotonic_time();
  const double dt = std::max<double>(1e-3, double(now - r->last_us) / 1e6);
  std::printf(
      "ti-serve: %.1f frames/s, %.0f kbit/s, %llu frames (%llu key); viewers: %d RTSP, %d web; "
      "joins %llu, key frame requests %llu\n",
      double(s.frames - r->last.frames) / dt, double(s.bytes - r->last.bytes) * 8 / 1000 / dt,
      (unsigned long long)s.frames, (unsigned long long)s.key_frames, s.viewers_of("rtsp"),
      s.viewers_of("web"), (unsigned long long)s.joins, (unsigned long long)s.key_requests);
  std::fflush(stdout);
  r->last = s;
  r->last_us = now;
  return G_SOURCE_CONTINUE;
}

int run(int argc, char** argv) {
  Options o;
  if (const int rc = parse(argc, argv, o))
    return rc < 0 ? 0 : rc;
  GMainLoop* loop = g_main_loop_new(nullptr, FALSE);
  std::shared_ptr<FrameHub> hub;
  std::unique_ptr<LiveSource> live;
  std::unique_ptr<ReplaySource> replay;
  std::string error;
  // The servers first: a live site takes seconds to build its studio.
  if (o.replay.empty())
    live = std::make_unique<LiveSource>(o, hub, loop);
  else
    replay = std::make_unique<ReplaySource>(o, hub, loop);
  bool started = start_rtsp(o, hub, error);
  if (started && o.http_port > 0) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(std::filesystem::path(o.web_root) / "index.html", ec))
      std::fprintf(stderr, "ti-serve: warning: no index.html in %s: no viewer page\n",
                   o.web_root.c_str());
    else if (!std::filesystem::is_directory(std::filesystem::path(o.web_root) / "node_modules", ec))
      std::fprintf(stderr,
                   "ti-serve: warning: %s/node_modules is missing (npm ci --prefix %s): the page "
                   "will not load three.js\n",
                   o.web_root.c_str(), o.web_root.c_str());
    started = start_web(o, hub, error);
  }
  if (started)
    started = live ? live->start(error) : replay->start(error);
  if (!started) {
    std::fprintf(stderr, "ti-serve: %s\n", error.c_str());
    hub->end();
    g_main_loop_unref(loop);
    return 1;
  }
  std::printf("ti-serve: serving rtsp://%s:%d/site", o.address.c_str(), o.rtsp_port);
  if (o.http_port > 0)
    std::printf(" and http://%s:%d/", o.address.c_str(), o.http_port);
  std::printf(" (%s)\n", o.replay.empty() ? "the live studio site" : o.replay.c_str());
  std::fflush(stdout);
  // Interrupted: the viewers are told the stream ended (RTSP EOS, WebSocket close), and the main
  // loop runs half a second more to send them that.
  struct Stop {
    GMainLoop* loop;
    std::shared_ptr<FrameHub> hub;
  } stop{loop, hub};
  auto quit = [](gpointer data) -> gboolean {
    auto* st = static_cast<Stop*>(data);
    std::fprintf(stderr, "ti-serve: interrupted\n");
    st->hub->end();
    g_timeout_add(
        500,
        [](gpointer l) { return g_main_loop_quit(static_cast<GMainLoop*>(l)), G_SOURCE_REMOVE; },
        st->loop);
    return G_SOURCE_REMOVE;
  };
  g_unix_signal_add(SIGINT, quit, &stop);
  g_unix_signal_add(SIGTERM, quit, &stop);
  Report report{hub, {}};
  if (!o.quiet)
    g_timeout_add_seconds(1, print_stats, &report);
  g_main_loop_run(loop);
  print_stats(&report);
  const bool failed = live && live->failed;
  hub->end();
  live.reset();
  replay.reset();
  g_main_loop_unref(loop);
  return failed ? 1 : 0;
}

}  // namespace
}  // namespace ti::serve

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  // Without GST_PLUGIN_PATH, the build's own plugin.
  if (GstElementFactory* f = gst_element_factory_find("rtptiskelpay"))
    gst_object_unref(f);
  else
    gst_registry_scan_path(gst_registry_get(), TI_PLUGIN_DIR);
  GstElementFactory* f = gst_element_factory_find("rtptiskelpay");
  if (!f) {
    std::fprintf(stderr,
                 "ti-serve: the teleimmersion plugin is not found (not in %s either): set "
                 "GST_PLUGIN_PATH to its directory, e.g. build/plugins\n",
                 TI_PLUGIN_DIR);
    return 1;
  }
  gst_object_unref(f);
  return ti::serve::run(argc, argv);
}
