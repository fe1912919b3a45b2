// ti-demo: the project's main job, run by the README's first command.
//
// It films the synthetic studio's performer with all 12 clusters of the virtual rig
// (12 x tistudiosrc), computes every cluster's depth and registered colour (12 x titrinocular,
// which first learn the empty studio from 10 frames), fuses the clusters into one point cloud
// per frame (tifuse) and writes the clouds as PLY files (tiplyenc). The same clouds go through
// the skeleton codec (tiskelenc tracks the skeleton from the studio's first pose and codes
// motion plus residuals; tiskeldec decodes them) and ticompare measures the decoded clouds
// against the fused ones. It prints, per second of stream, the coded size, the compression
// ratio and the rendered PSNR and, at the end, what it made: clouds, points, time per stage,
// how far the fused points lie from the performer's true surface (the studio knows it), and the
// codec's figures over the whole stream. Then it reads the PLY files back to check them.
//
// Usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] [--body B] [--seed S]
//                [--truth] [--residual-level L] [--key-frame-interval K]
#include <gst/gst.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/file.h"
#include "core/ply.h"
#include "gst/cloud_buffer.h"
#include "gst/pose_meta.h"
#include "metrics/surface_distance.h"
#include "studio/performer.h"
#include "studio/studio.h"

namespace fs = std::filesystem;

namespace {

constexpr int kClusters = 12;
constexpr int kEmptyFrames = 10;  // the empty studio, for the background model
constexpr std::size_t kDistanceStride = 7;

struct Options {
  int frames = 30;
  fs::path out = "demo-output";
  int width = 320;
  std::string motion;
  std::string body;
  unsigned long long seed = 0;
  bool truth = false;
  int residual_level = 25;
  int key_interval = 150;
};

// The codec's figures of one second of stream (15 frames), from the bus messages.
struct Second {
  int frames = 0, key_frames = 0;
  double bytes = 0, raw_bytes = 0;
  int measured = 0;
  double psnr_db = 0, foreground_psnr_db = 0;  // sums over the measured frames

  void print(int index) const {
    std::printf("  second %d: %d frames (%d key), %.1f kB per frame, ratio %.0f:1, %.2f Mbit/s",
                index, frames, key_frames, frames ? bytes / frames / 1e3 : 0.0,
                bytes > 0 ? raw_bytes / bytes : 0.0, bytes * 8 / 1e6 * 15 / std::max(frames, 1));
    if (measured)
      std::printf(", PSNR %.2f dB (foreground %.2f dB)", psnr_db / measured,
                  foreground_psnr_db / measured);
    std::printf("\n");
    std::fflush(stdout);
  }
};

// What the probe on the fused clouds sees (streaming thread; read after the pipeline stopped).
struct Progress {
  int total = 0;
  int clouds = 0;
  std::size_t points = 0;
  std::chrono::steady_clock::time_point start;
  std::unique_ptr<ti::studio::Performer> performer;
  std::vector<double> distances_m;  // of every fused point to the true surface
  std::string problem;
};

// Learning frames (the empty studio) carry no pose: they are not written. Every other cloud is
// measured against the true surface of its pose.
GstPadProbeReturn on_cloud(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* p = static_cast<Progress*>(data);
  GstBuffer* buffer = GST_PAD_PROBE_INFO_BUFFER(info);
  const ti::gst::PoseSample* pose = ti::gst::get_pose_meta(buffer);
  if (!pose)
    return GST_PAD_PROBE_DROP;
  try {
    const ti::gst::MappedCloud cloud(buffer);
    const ti::studio::PosedBody posed = p->performer->pose(pose->t_s);
    const ti::metrics::SurfaceDistance surface(posed.positions, p->performer->body().triangles);
    const ti::gst::CloudView& v = cloud.view();
    // A sample of 1 in kDistanceStride points spread over the cloud is plenty for the
    // distribution (the fusion tests and benchmark measure every point).
    for (std::size_t i = 0; i < v.count; i += kDistanceStride)
      p->distances_m.push_back(surface.distance(v.position(i), 0.05));
    p->points += v.count;
  } catch (const std::exception& e) {
    p->problem = e.what();
  }
  ++p->clouds;
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - p->start).count();
  // One line per second of stream (every 15 frames) and at the end.
  if (p->clouds % 15 == 0 || p->clouds == p->total) {
    std::printf("  cloud %d/%d  %.1f s\n", p->clouds, p->total, s);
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
    } else if (a == "--truth") {
      o.truth = true;
    } else if (a == "--residual-level" && (v = value())) {
      o.residual_level = std::atoi(v);
    } else if (a == "--key-frame-interval" && (v = value())) {
      o.key_interval = std::atoi(v);
    } else {
      std::fprintf(stderr,
                   "usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] "
                   "[--body procedural|procedural-fine|MAKEHUMAN_DIR] [--seed S] [--truth] "
                   "[--residual-level 0..100] [--key-frame-interval K]\n");
      return false;
    }
  }
  if (o.frames < 1 || o.width < 64 || o.width > 1280 || o.width % 4 || o.residual_level < 0 ||
      o.residual_level > 100 || o.key_interval < 0) {
    std::fprintf(stderr,
                 "ti-demo: need --frames >= 1, --width a multiple of 4 in 64..1280, "
                 "--residual-level in 0..100 and --key-frame-interval >= 0\n");
    return false;
  }
  return true;
}

double stat_double(GstElement* e, const char* field) {
  GstStructure* stats = nullptr;
  g_object_get(e, "stats", &stats, nullptr);
  double v = 0;
  if (stats) {
    gst_structure_get_double(stats, field, &v);
    gst_structure_free(stats);
  }
  return v;
}

std::string quote_arg(const std::string& s) {
  return "\"" + s + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options o;
  if (!parse(argc, argv, o))
    return 2;
  const int w = o.width, h = o.width * 3 / 4;
  const fs::path clouds = o.out / "clouds";
  const fs::path rig = o.out / "rig.yaml";
  std::error_code ec;
  fs::create_directories(clouds, ec);
  for (const auto& e : fs::directory_iterator(clouds, ec))
    if (e.path().extension() == ".ply")
      fs::remove(e.path(), ec);
  fs::remove(rig, ec);  // the studio writes the rig it renders with

  // The performer as the studio animates it, for the true surface of every frame.
  Progress progress;
  progress.total = o.frames;
  try {
    ti::studio::StudioSettings settings;
    settings.motion_path = o.motion;
    if (!o.body.empty())
      settings.body = o.body;
    const ti::studio::SharedBody body = ti::studio::shared_body(settings.body);
    const ti::studio::Performance performance =
        ti::studio::make_performance(settings, *body.skeleton);
    progress.performer =
        std::make_unique<ti::studio::Performer>(*body.skeleton, body.body, performance.motion);
    std::printf(
        "ti-demo: synthetic studio, %d clusters at %dx%d, %d frames at 15 fps after %d "
        "of the empty studio\n  motion: %s\n  body: %s\n  depth: %s\n",
        kClusters, w, h, o.frames, kEmptyFrames, performance.description.c_str(),
        settings.body.c_str(),
        o.truth ? "the studio's ground truth" : "titrinocular (trinocular stereo)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ti-demo: %s\n", e.what());
    return 1;
  }

  // The fused clouds: to PLY files, through the codec, and as the reference of the comparison.
  std::string launch =
      "tifuse name=fuse ! tee name=t ! queue ! tiplyenc name=ply ! multifilesink location=" +
      quote_arg((clouds / "cloud-%04d.ply").string()) +
      " t. ! queue ! tiskelenc name=enc residual-level=" + std::to_string(o.residual_level) +
      " key-frame-interval=" + std::to_string(o.key_interval) +
      " ! tiskeldec name=dec ! cmp.test t. ! queue ! cmp.reference ticompare name=cmp "
      "geometry=false"
      " ! fakesink";
  for (int i = 0; i < kClusters; ++i) {
    const std::string n = std::to_string(i);
    launch += " tistudiosrc name=studio" + n + " cluster=" + n +
              " empty-frames=" + std::to_string(kEmptyFrames) +
              " num-buffers=" + std::to_string(o.frames + kEmptyFrames) +
              " seed=" + std::to_string(o.seed) + " rig=" + quote_arg(rig.string());
    if (!o.motion.empty())
      launch += " motion=" + quote_arg(o.motion);
    if (!o.body.empty())
      launch += " body=" + quote_arg(o.body);
    if (o.truth)
      launch += " output=rgbd ! video/x-ti-rgbd";
    else
      launch += " ! video/x-ti-cluster";
    launch += ",width=" + std::to_string(w) + ",height=" + std::to_string(h);
    if (!o.truth)
      launch += " ! titrinocular name=depth" + n + " learn-frames=" + std::to_string(kEmptyFrames);
    launch += " ! queue ! fuse.sink_" + n;
  }
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(launch.c_str(), &err);
  if (!pipeline || err) {
    std::fprintf(stderr, "ti-demo: cannot build the pipeline: %s\n", err ? err->message : "?");
    return 1;
  }
  // On the fused clouds, before the tee: the learning frames stop there.
  GstElement* fused = gst_bin_get_by_name(GST_BIN(pipeline), "fuse");
  GstPad* pad = gst_element_get_static_pad(fused, "src");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, on_cloud, &progress, nullptr);
  gst_object_unref(pad);
  gst_object_unref(fused);

  progress.start = std::chrono::steady_clock::now();
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  // The codec's and the comparison's messages, one line per second of stream.
  // Second k holds frames 15 k .. 15 k + 14 of both the encoder's and the comparison's
  // messages (they see the same frames in order; the comparison comes last).
  std::vector<Second> per_second;
  Second total;
  int encoded = 0, compared = 0, per_second_printed = 0;
  auto at = [&](int frame) -> Second& {
    const std::size_t k = std::size_t(frame / 15);
    if (per_second.size() <= k)
      per_second.resize(k + 1);
    return per_second[k];
  };
  GstMessage* msg = nullptr;
  for (;;) {
    msg = gst_bus_timed_pop_filtered(
        bus, GST_CLOCK_TIME_NONE,
        (GstMessageType)(GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_ELEMENT));
    if (GST_MESSAGE_TYPE(msg) != GST_MESSAGE_ELEMENT)
      break;
    const GstStructure* st = gst_message_get_structure(msg);
    if (gst_structure_has_name(st, "ti-skelenc")) {
      guint64 bytes = 0, points = 0;
      gboolean key = FALSE;
      gst_structure_get_uint64(st, "bytes", &bytes);
      gst_structure_get_uint64(st, "input-points", &points);
      gst_structure_get_boolean(st, "key", &key);
      for (Second* s : {&at(encoded++), &total}) {
        ++s->frames;
        s->key_frames += key;
        s->bytes += double(bytes);
        s->raw_bytes += 15.0 * double(points);
      }
    } else if (gst_structure_has_name(st, "ti-compare")) {
      double psnr = 0, fg = 0;
      Second& second = at(compared);
      if (gst_structure_get_double(st, "psnr-db", &psnr) &&
          gst_structure_get_double(st, "foreground-psnr-db", &fg) && std::isfinite(psnr)) {
        for (Second* s : {&second, &total}) {
          ++s->measured;
          s->psnr_db += psnr;
          s->foreground_psnr_db += fg;
        }
      }
      if (++compared % 15 == 0) {
        second.print(per_second_printed + 1);
        ++per_second_printed;
      }
    }
    gst_message_unref(msg);
  }
  for (std::size_t k = std::size_t(per_second_printed); k < per_second.size(); ++k)
    if (per_second[k].frames)
      per_second[k].print(int(k) + 1);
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
  double render_ms = 0, depth_ms = 0;
  for (int i = 0; i < kClusters && ok; ++i) {
    const std::string n = std::to_string(i);
    GstElement* s = gst_bin_get_by_name(GST_BIN(pipeline), ("studio" + n).c_str());
    render_ms += stat_double(s, "mean-render-ms") / kClusters;
    gst_object_unref(s);
    if (GstElement* d = gst_bin_get_by_name(GST_BIN(pipeline), ("depth" + n).c_str())) {
      depth_ms += stat_double(d, "mean-ms") / kClusters;
      gst_object_unref(d);
    }
  }
  GstElement* enc = gst_bin_get_by_name(GST_BIN(pipeline), "enc");
  const double track_ms = stat_double(enc, "mean-track-ms"),
               encode_ms = stat_double(enc, "mean-encode-ms");
  gst_object_unref(enc);
  GstElement* dec = gst_bin_get_by_name(GST_BIN(pipeline), "dec");
  const double decode_ms = stat_double(dec, "mean-decode-ms");
  gst_object_unref(dec);
  GstElement* fuse = gst_bin_get_by_name(GST_BIN(pipeline), "fuse");
  const double fuse_ms = stat_double(fuse, "cpu-ms-mean");
  const double clusters_mean = stat_double(fuse, "clusters-mean");
  gst_object_unref(fuse);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  if (!ok)
    return 1;
  if (!progress.problem.empty()) {
    std::fprintf(stderr, "ti-demo: cannot measure a cloud: %s\n", progress.problem.c_str());
    return 1;
  }

  // Read the files back: one per performer frame, each a valid PLY with the cluster of every
  // point, as many points as were fused.
  int files = 0;
  std::size_t file_points = 0, min_clusters = kClusters;
  for (int f = 0; f < o.frames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "cloud-%04d.ply", f);
    try {
      const std::string bytes = ti::core::read_file(clouds / name, "cloud");
      const ti::core::PlyReadResult r = ti::core::read_ply(
          {reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, true);
      if (r.status != ti::core::PlyStatus::kComplete || !r.cloud.has_cluster())
        continue;
      ++files;
      file_points += r.cloud.size();
      std::vector<bool> seen(256);
      std::size_t n = 0;
      for (std::size_t i = 0; i < r.cloud.size(); ++i)
        if (!seen[r.cloud.cluster(i)]) {
          seen[r.cloud.cluster(i)] = true;
          ++n;
        }
      min_clusters = std::min(min_clusters, n);
    } catch (const ti::core::Error&) {
    }
  }
  const ti::metrics::DistanceSummary d = ti::metrics::summarise_distances(progress.distances_m);
  const double per_cloud = progress.clouds ? double(progress.points) / progress.clouds : 0.0;
  std::printf(
      "summary: %d clouds from %d clusters in %.2f s (%.1f frames/s including the %d "
      "learning frames)\n",
      progress.clouds, kClusters, seconds, (progress.clouds + kEmptyFrames) / seconds,
      kEmptyFrames);
  std::printf("  points per cloud: %.0f on average (%.1f clusters per fused frame)\n", per_cloud,
              clusters_mean);
  if (o.truth)
    std::printf(
        "  CPU per frame: render %.2f ms per cluster (true depth: no stereo), fusion %.2f "
        "ms for all clusters\n",
        render_ms, fuse_ms);
  else
    std::printf(
        "  CPU per frame: render %.2f ms per cluster, depth %.2f ms per cluster, fusion "
        "%.2f ms for all clusters\n",
        render_ms, depth_ms, fuse_ms);
  std::printf(
      "  skeleton codec (residual level %d, a key frame every %d): %.1f kB per frame, ratio "
      "%.0f:1, %.2f Mbit/s at 15 frames/s, %d key frames; rendered PSNR %.2f dB (foreground "
      "%.2f dB) over %d frames; CPU per frame: tracking %.2f ms, coding %.2f ms, decoding "
      "%.2f ms\n",
      o.residual_level, o.key_interval, total.frames ? total.bytes / total.frames / 1e3 : 0.0,
      total.bytes > 0 ? total.raw_bytes / total.bytes : 0.0,
      total.bytes * 8 / 1e6 * 15 / std::max(total.frames, 1), total.key_frames,
      total.measured ? total.psnr_db / total.measured : 0.0,
      total.measured ? total.foreground_psnr_db / total.measured : 0.0, total.measured, track_ms,
      encode_ms, decode_ms);
  std::printf(
      "  distance to the true surface (1 in %zu points): median %.1f mm, mean %.1f "
      "mm, 95th percentile %.1f mm; %.1f %% of the points within 1 cm\n",
      kDistanceStride, d.median_m * 1e3, d.mean_m * 1e3, d.p95_m * 1e3,
      d.count ? 100.0 * double(d.count - d.above_1cm) / double(d.count) : 0.0);
  std::printf("  point clouds: %s/cloud-0000.ply .. cloud-%04d.ply (%d files, %zu points)\n",
              clouds.string().c_str(), o.frames - 1, files, file_points);
  std::printf("  rig file: %s (%s)\n", rig.string().c_str(),
              fs::exists(rig) ? "written by the studio" : "MISSING");
  const bool good = files == o.frames && progress.clouds == o.frames && total.frames == o.frames &&
                    total.measured == o.frames && file_points == progress.points &&
                    per_cloud > 1000 && min_clusters == std::size_t(kClusters) && fs::exists(rig);
  if (!good) {
    std::fprintf(stderr,
                 "ti-demo: the output is incomplete (%d of %d files, %zu of %zu points, at "
                 "least %zu clusters per cloud)\n",
                 files, o.frames, file_points, progress.points, min_clusters);
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
