// ti-demo: the project's main job, run by the README's first command.
//
// It films the synthetic studio's performer with all 12 clusters of the virtual rig
// (12 x tistudiosrc), tiles the 12 colour views into one picture per frame with `compositor`
// and writes them as PNG files, writes the rig file the studio rendered with, prints progress
// while it runs and a summary at the end, and checks what it wrote. Later stages (depth, fusion,
// compression, rendering) join this job as they are built.
//
// Usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] [--body B] [--seed S]
#include <gst/gst.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr int kClusters = 12;

struct Options {
  int frames = 30;
  fs::path out = "demo-output";
  int width = 320;
  std::string motion;
  std::string body;
  unsigned long long seed = 0;
};

struct Progress {
  int frames = 0;
  int total = 0;
  std::chrono::steady_clock::time_point start;
};

GstPadProbeReturn count_frame(GstPad*, GstPadProbeInfo*, gpointer data) {
  auto* p = static_cast<Progress*>(data);
  ++p->frames;
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - p->start).count();
  // One line per second of stream (every 15 frames) and at the end.
  if (p->frames % 15 == 0 || p->frames == p->total) {
    std::printf("  frame %d/%d  %.1f s\n", p->frames, p->total, s);
    std::fflush(stdout);
  }
  return GST_PAD_PROBE_OK;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--frames" && (v = value())) {
      o.frames = std::atoi(v);
    } else if (a == "--out" && (v = value())) {
      o.out = v;
    } else if (a == "--width" && (v = value())) {
      o.width = std::atoi(v);
    } else if (a == "--motion" && (v = value())) {
      o.motion = v;
    } else if (a == "--body" && (v = value())) {
      o.body = v;
    } else if (a == "--seed" && (v = value())) {
      o.seed = std::strtoull(v, nullptr, 10);
    } else {
      std::fprintf(stderr,
                   "usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] "
                   "[--body procedural|procedural-fine|MAKEHUMAN_DIR] [--seed S]\n");
      return false;
    }
  }
  if (o.frames < 1 || o.width < 64 || o.width > 1280 || o.width % 4) {
    std::fprintf(stderr, "ti-demo: need --frames >= 1 and --width a multiple of 4 in 64..1280\n");
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options o;
  if (!parse(argc, argv, o))
    return 2;
  const int w = o.width, h = o.width * 3 / 4;
  const fs::path tiles = o.out / "tiles";
  const fs::path rig = o.out / "rig.yaml";
  std::error_code ec;
  fs::create_directories(tiles, ec);
  for (const auto& e : fs::directory_iterator(tiles, ec))
    if (e.path().extension() == ".png")
      fs::remove(e.path(), ec);
  fs::remove(rig, ec);  // the studio writes the rig it renders with

  // 4 x 3 tiles; cluster i at column i % 4, row i / 4.
  std::string launch = "compositor name=mix background=black";
  for (int i = 0; i < kClusters; ++i)
    launch += " sink_" + std::to_string(i) + "::xpos=" + std::to_string((i % 4) * w) + " sink_" +
              std::to_string(i) + "::ypos=" + std::to_string((i / 4) * h);
  launch += " ! video/x-raw,width=" + std::to_string(4 * w) + ",height=" + std::to_string(3 * h) +
            " ! videoconvert ! pngenc compression-level=1 ! multifilesink name=sink location=\"" +
            (tiles / "frame-%04d.png").string() + "\"";
  for (int i = 0; i < kClusters; ++i) {
    launch += " tistudiosrc name=studio" + std::to_string(i) + " cluster=" + std::to_string(i) +
              " output=colour num-buffers=" + std::to_string(o.frames) +
              " seed=" + std::to_string(o.seed) + " rig=\"" + rig.string() + "\"";
    if (!o.motion.empty())
      launch += " motion=\"" + o.motion + "\"";
    launch += " ! video/x-raw,width=" + std::to_string(w) + ",height=" + std::to_string(h) +
              ",framerate=15/1 ! mix.sink_" + std::to_string(i);
  }
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(launch.c_str(), &err);
  if (!pipeline || err) {
    std::fprintf(stderr, "ti-demo: cannot build the pipeline: %s\n", err ? err->message : "?");
    return 1;
  }
  std::printf(
      "ti-demo: synthetic studio, %d clusters at %dx%d, %d frames at 15 fps, motion: %s, body: "
      "%s\n",
      kClusters, w, h, o.frames, o.motion.empty() ? "procedural tai-chi form" : o.motion.c_str(),
      o.body.empty() ? "procedural" : o.body.c_str());
  Progress progress{0, o.frames, std::chrono::steady_clock::now()};
  GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
  GstPad* pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, count_frame, &progress, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);

  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(
      bus, GST_CLOCK_TIME_NONE, (GstMessageType)(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  bool ok = true;
  if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gchar* debug = nullptr;
    gst_message_parse_error(msg, &e, &debug);
    std::fprintf(stderr, "ti-demo: error from %s: %s\n  %s\n", GST_OBJECT_NAME(msg->src),
                 e->message, debug ? debug : "");
    g_error_free(e);
    g_free(debug);
    ok = false;
  }
  gst_message_unref(msg);
  gst_object_unref(bus);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - progress.start).count();
  double render_ms = 0;
  for (int i = 0; i < kClusters && ok; ++i) {
    GstElement* s = gst_bin_get_by_name(GST_BIN(pipeline), ("studio" + std::to_string(i)).c_str());
    GstStructure* stats = nullptr;
    g_object_get(s, "stats", &stats, nullptr);
    double ms = 0;
    gst_structure_get_double(stats, "mean-render-ms", &ms);
    render_ms += ms / kClusters;
    gst_structure_free(stats);
    gst_object_unref(s);
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  if (!ok)
    return 1;

  // Check what was written: one picture per frame, the right size, not blank; and the rig.
  int pictures = 0;
  cv::Mat last;
  for (int f = 0; f < o.frames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame-%04d.png", f);
    const cv::Mat img = cv::imread((tiles / name).string(), cv::IMREAD_COLOR);
    if (img.empty())
      continue;
    ++pictures;
    last = img;
  }
  cv::Scalar mean, stddev;
  if (!last.empty())
    cv::meanStdDev(last, mean, stddev);
  std::printf(
      "summary: %d frames x %d clusters in %.2f s (%.1f rig frames/s, mean %.2f ms to "
      "render one cluster frame, CPU)\n",
      progress.frames, kClusters, seconds, progress.frames / seconds, render_ms);
  std::printf("  tiled colour views: %s/frame-0000.png .. frame-%04d.png (%d pictures, %dx%d)\n",
              tiles.string().c_str(), o.frames - 1, pictures, last.cols, last.rows);
  std::printf("  rig file: %s (%s)\n", rig.string().c_str(),
              fs::exists(rig) ? "written by the studio" : "MISSING");
  const bool good = pictures == o.frames && last.cols == 4 * w && last.rows == 3 * h &&
                    stddev[0] > 10 && fs::exists(rig);
  if (!good) {
    std::fprintf(stderr, "ti-demo: the output is incomplete or blank (%d of %d pictures)\n",
                 pictures, o.frames);
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
