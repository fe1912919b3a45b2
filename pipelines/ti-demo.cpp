// ti-demo: the project's main job, run by the README's first command.
//
// Today it exercises every element that exists: it renders a sequence of coloured point clouds,
// writes them to PLY files with `appsrc ! tiplyenc ! multifilesink` in each PLY format, reads
// them back with `multifilesrc ! tiplydec ! appsink`, checks that every point and colour came
// back bit for bit, and prints a summary. The input is a procedural stand-in (a rotating,
// coloured torus knot of about 75,000 points, the size of one fused frame of a person) until
// the synthetic studio source exists; then this job grows into studio -> compression -> render.
//
// Usage: ti-demo [--frames N] [--points N] [--out DIR]
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/point_cloud.h"
#include "gst/cloud_buffer.h"

namespace fs = std::filesystem;
using ti::core::PointCloud;

namespace {

struct Options {
  int frames = 10;
  int points = 75000;
  fs::path out = "demo-output";
};

constexpr int kFpsNum = 15;

// A (3, 2) torus knot tube around the y axis, 1 m tall, centred 1 m above the floor, turned by
// `angle`. Colour follows the position along the knot; the cluster index is the azimuth sector
// of twelve, as if seen by a 12-cluster rig.
PointCloud torus_knot(int n, double angle) {
  PointCloud c;
  c.set_has_cluster(true);
  c.reserve(n);
  const int rings = 24;
  const int along = std::max(1, n / rings);
  for (int i = 0; i < along; ++i) {
    const double t = 2 * std::numbers::pi * i / along;
    const double r = 0.3 + 0.12 * std::cos(3 * t);
    const Eigen::Vector3d centre(r * std::cos(2 * t), 1.0 + 0.12 * std::sin(3 * t) * 2.5,
                                 r * std::sin(2 * t));
    const double t2 = t + 1e-3;
    const double r2 = 0.3 + 0.12 * std::cos(3 * t2);
    const Eigen::Vector3d ahead(r2 * std::cos(2 * t2), 1.0 + 0.12 * std::sin(3 * t2) * 2.5,
                                r2 * std::sin(2 * t2));
    const Eigen::Vector3d tangent = (ahead - centre).normalized();
    const Eigen::Vector3d u = tangent.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d v = tangent.cross(u);
    for (int k = 0; k < rings && c.size() < static_cast<std::size_t>(n); ++k) {
      const double phi = 2 * std::numbers::pi * k / rings;
      Eigen::Vector3d p = centre + 0.04 * (std::cos(phi) * u + std::sin(phi) * v);
      p = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()) * p;
      const auto byte = [](double x) {
        return static_cast<std::uint8_t>(std::lround(127.5 + 127.5 * x));
      };
      const double azimuth = std::atan2(p.z(), p.x()) + std::numbers::pi;
      c.push_back(
          p.cast<float>(), {byte(std::cos(t)), byte(std::cos(t + 2.1)), byte(std::cos(t + 4.2))},
          static_cast<std::uint8_t>(static_cast<int>(azimuth / (2 * std::numbers::pi) * 12) % 12));
    }
  }
  return c;
}

// Waits for EOS or an error on `pipeline`'s bus; prints the error.
bool run_to_eos(GstElement* pipeline, const char* what) {
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(
      bus, 120 * GST_SECOND, (GstMessageType)(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  bool ok = msg && GST_MESSAGE_TYPE(msg) == GST_MESSAGE_EOS;
  if (!msg)
    std::fprintf(stderr, "ti-demo: %s: no end of stream after 120 s\n", what);
  if (msg && !ok) {
    GError* err = nullptr;
    gchar* dbg = nullptr;
    gst_message_parse_error(msg, &err, &dbg);
    std::fprintf(stderr, "ti-demo: %s: %s (%s)\n", what, err->message, dbg ? dbg : "");
    g_error_free(err);
    g_free(dbg);
  }
  if (msg)
    gst_message_unref(msg);
  gst_object_unref(bus);
  return ok;
}

GstElement* launch(const std::string& description) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(description.c_str(), &err);
  if (!p || err) {
    std::fprintf(stderr, "ti-demo: cannot build '%s': %s\n", description.c_str(),
                 err ? err->message : "?");
    g_clear_error(&err);
    if (p)
      gst_object_unref(p);
    return nullptr;
  }
  return p;
}

struct FormatResult {
  std::string format;
  std::uintmax_t bytes = 0;
  int frames_back = 0;
  int identical = 0;
  double write_ms = 0, read_ms = 0;
};

bool write_frames(const std::vector<PointCloud>& frames, const std::string& format,
                  const fs::path& dir, FormatResult& res) {
  const std::string desc = "appsrc name=src format=time caps=\"application/x-ti-cloud,framerate=" +
                           std::to_string(kFpsNum) + "/1\" ! tiplyenc format=" + format +
                           " ! multifilesink location=\"" + (dir / "frame%05d.ply").string() + "\"";
  GstElement* p = launch(desc);
  if (!p)
    return false;
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  gst_element_set_state(p, GST_STATE_PLAYING);
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    GstBuffer* b = ti::gst::cloud_to_buffer(frames[i]);
    GST_BUFFER_PTS(b) = gst_util_uint64_scale(i, GST_SECOND, kFpsNum);
    GST_BUFFER_DURATION(b) = gst_util_uint64_scale(1, GST_SECOND, kFpsNum);
    if (gst_app_src_push_buffer(GST_APP_SRC(src), b) != GST_FLOW_OK)
      break;
  }
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  const bool ok = run_to_eos(p, ("writing " + format).c_str());
  res.write_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(p);
  for (const auto& e : fs::directory_iterator(dir))
    res.bytes += e.file_size();
  return ok;
}

bool read_frames(const std::vector<PointCloud>& frames, const std::string& format,
                 const fs::path& dir, FormatResult& res) {
  const std::string desc = "multifilesrc location=\"" + (dir / "frame%05d.ply").string() +
                           "\" stop-index=" + std::to_string(frames.size() - 1) +
                           " caps=\"application/x-ply,framerate=" + std::to_string(kFpsNum) +
                           "/1\" ! tiplydec ! appsink name=sink sync=false";
  GstElement* p = launch(desc);
  if (!p)
    return false;
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "sink");
  gst_element_set_state(p, GST_STATE_PLAYING);
  const auto t0 = std::chrono::steady_clock::now();
  bool ok = true;
  while (GstSample* s = gst_app_sink_pull_sample(GST_APP_SINK(sink))) {
    try {
      const PointCloud back = ti::gst::cloud_from_buffer(gst_sample_get_buffer(s));
      if (res.frames_back < static_cast<int>(frames.size()) && back == frames[res.frames_back])
        ++res.identical;
    } catch (const ti::core::Error& e) {
      std::fprintf(stderr, "ti-demo: reading %s: %s\n", format.c_str(), e.what());
      ok = false;
    }
    ++res.frames_back;
    gst_sample_unref(s);
  }
  res.read_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ok = run_to_eos(p, ("reading " + format).c_str()) && ok;
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(p);
  return ok;
}

bool parse_args(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--frames" && has_value) {
      o.frames = std::atoi(argv[++i]);
    } else if (a == "--points" && has_value) {
      o.points = std::atoi(argv[++i]);
    } else if (a == "--out" && has_value) {
      o.out = argv[++i];
    } else {
      std::fprintf(stderr, "usage: ti-demo [--frames N] [--points N] [--out DIR]\n");
      return false;
    }
  }
  if (o.frames < 1 || o.points < 1) {
    std::fprintf(stderr, "ti-demo: --frames and --points must be positive\n");
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options opt;
  if (!parse_args(argc, argv, opt))
    return 2;

  std::printf("ti-demo: %d frames of ~%d points at %d fps (procedural stand-in for the studio)\n",
              opt.frames, opt.points, kFpsNum);
  std::vector<PointCloud> frames;
  for (int i = 0; i < opt.frames; ++i)
    frames.push_back(torus_knot(opt.points, 0.05 * i));
  const std::size_t points = frames[0].size();
  const auto box = frames[0].bounds();
  std::printf("  frame 0: %zu points, bounds x [%.2f, %.2f] y [%.2f, %.2f] z [%.2f, %.2f] m\n",
              points, box.min_m.x(), box.max_m.x(), box.min_m.y(), box.max_m.y(), box.min_m.z(),
              box.max_m.z());

  std::vector<FormatResult> results;
  bool ok = true;
  for (const char* format : {"binary-little-endian", "binary-big-endian", "ascii"}) {
    const fs::path dir = opt.out / format;
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    FormatResult r;
    r.format = format;
    std::printf("  %-21s writing %d files to %s ...\n", format, opt.frames, dir.c_str());
    ok = write_frames(frames, format, dir, r) && ok;
    std::printf("  %-21s reading them back ...\n", format);
    ok = read_frames(frames, format, dir, r) && ok;
    if (r.identical != opt.frames)
      ok = false;
    results.push_back(r);
  }

  const double raw = 15.0 * points;  // bytes per frame: 3 x float32 + 3 x uint8 per point
  std::printf("\n  %-21s %7s %12s %10s %10s %10s %10s\n", "PLY format", "frames", "bytes/frame",
              "bytes/pt", "identical", "write ms", "read ms");
  for (const auto& r : results) {
    const double per_frame = static_cast<double>(r.bytes) / opt.frames;
    std::printf("  %-21s %7d %12.0f %10.2f %7d/%-2d %10.1f %10.1f\n", r.format.c_str(),
                r.frames_back, per_frame, per_frame / points, r.identical, opt.frames, r.write_ms,
                r.read_ms);
  }
  std::printf("  raw cloud: %.0f bytes/frame (15 bytes/point), %.1f Mbit/s at %d fps\n", raw,
              raw * 8 * kFpsNum / 1e6, kFpsNum);
  std::printf("ti-demo: %s\n", ok ? "every frame came back bit-exact" : "FAILED");
  return ok ? 0 : 1;
}
