// Site A of the main job: the synthetic studio filmed by the 12 clusters, depth (titrinocular, or
// the studio's true depth), fusion, the PLY files, the skeleton codec and RTP with RTCP to site B.
// The fused clouds also go to site B over TCP, only so that site B can measure what it decoded
// against them and show both side by side. See ti-demo.h.
#include <gst/gst.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "gst/cloud_buffer.h"
#include "gst/pose_meta.h"
#include "io/file.h"
#include "io/ply.h"
#include "metrics/surface_distance.h"
#include "studio/performer.h"
#include "studio/studio.h"
#include "ti-demo-key.h"
#include "ti-demo.h"

namespace fs = std::filesystem;

namespace ti::demo {
namespace {

constexpr std::size_t kDistanceStride = 7;
constexpr std::size_t kDistanceSample = 1 << 18;
// The PLY files read back at the end: the last this many (all are checked to be there), so that
// the run ends within seconds however long it was.
constexpr std::size_t kReadBack = 10;

// The fused points' distances to the true surface over a run of any length in bounded memory:
// count, mean and the share within 1 cm of all of them, the median and the 95th percentile from
// a uniform sample of at most kDistanceSample (reservoir sampling, a fixed seed).
struct DistanceSample {
  std::vector<double> kept_m;
  std::size_t seen = 0, above_1cm = 0;
  double sum_m = 0;
  std::mt19937_64 random{1};
  void add(double d_m) {
    ++seen;
    sum_m += d_m;
    above_1cm += d_m > 0.01;
    if (kept_m.size() < kDistanceSample) {
      kept_m.push_back(d_m);
    } else {
      const std::size_t slot = std::uniform_int_distribution<std::size_t>(0, seen - 1)(random);
      if (slot < kDistanceSample)
        kept_m[slot] = d_m;
    }
  }
};

// What the probes see (streaming threads; `lock` guards it).
struct SiteA {
  std::mutex lock;
  int clouds = 0;
  std::size_t points = 0;
  // The points of the last clouds, as many as will be read back.
  std::deque<std::size_t> recent_points;
  std::size_t read_back = kReadBack;
  std::unique_ptr<studio::Performer> performer;
  DistanceSample distances;  // of the fused points (1 in kDistanceStride) to the true surface
  std::string problem;
  std::map<guint64, std::int64_t> encoder_in_ns;  // by running time
  GstClockTime next_pts = GST_CLOCK_TIME_NONE;
};

// On the fused clouds, before the clock. Learning frames (the empty studio) carry no pose: they
// stop here. Every other cloud is measured against the true surface of its pose and timestamped
// as a live site would capture it: 1/15 s after the one before, or now when the site is late
// (the clock then holds each cloud until its time, so that the stream runs at 15 frames/s at
// most, and RTP carries to site B when each frame was really ready).
GstPadProbeReturn on_fused(GstPad* pad, GstPadProbeInfo* info, gpointer data) {
  auto* a = static_cast<SiteA*>(data);
  GstBuffer* buffer = GST_PAD_PROBE_INFO_BUFFER(info);
  const gst::PoseSample* pose = gst::get_pose_meta(buffer);
  if (!pose)
    return GST_PAD_PROBE_DROP;
  std::vector<double> distances;
  std::size_t points = 0;
  std::string problem;
  try {
    const gst::MappedCloud cloud(buffer);
    const studio::PosedBody posed = a->performer->pose(pose->t_s);
    const metrics::SurfaceDistance surface(posed.positions, a->performer->body().triangles);
    const gst::CloudView& v = cloud.view();
    // A sample of 1 in kDistanceStride points spread over the cloud is plenty for the
    // distribution (the fusion tests and benchmark measure every point).
    for (std::size_t i = 0; i < v.count; i += kDistanceStride)
      distances.push_back(surface.distance(v.position(i), 0.05));
    points = v.count;
  } catch (const std::exception& e) {
    problem = e.what();
  }
  // The running time, once the pipeline plays (the first cloud may come while it prerolls).
  GstElement* element = gst_pad_get_parent_element(pad);
  GstClockTime now = GST_CLOCK_TIME_NONE;
  GstClock* clock = element ? gst_element_get_clock(element) : nullptr;
  if (clock && GST_STATE(element) == GST_STATE_PLAYING) {
    const GstClockTime t = gst_clock_get_time(clock), base = gst_element_get_base_time(element);
    if (t >= base)
      now = t - base;
  }
  if (clock)
    gst_object_unref(clock);
  if (element)
    gst_object_unref(element);
  buffer = gst_buffer_make_writable(buffer);
  GST_PAD_PROBE_INFO_DATA(info) = buffer;
  std::lock_guard<std::mutex> g(a->lock);
  GstClockTime pts = GST_BUFFER_PTS(buffer);
  if (GST_CLOCK_TIME_IS_VALID(a->next_pts))
    pts = GST_CLOCK_TIME_IS_VALID(now) ? std::max(a->next_pts, now) : a->next_pts;
  else if (GST_CLOCK_TIME_IS_VALID(now))
    pts = now;
  if (GST_CLOCK_TIME_IS_VALID(pts)) {
    GST_BUFFER_PTS(buffer) = pts;
    GST_BUFFER_DURATION(buffer) = GST_SECOND / kFrameRate;
    a->next_pts = pts + GST_SECOND / kFrameRate;
  }
  GST_BUFFER_OFFSET(buffer) = guint64(a->clouds);
  // The frame's performance time in microseconds, for site B's fidelity measure (the TCP link's
  // GDP framing keeps the offsets but no metas).
  GST_BUFFER_OFFSET_END(buffer) = guint64(std::llround(pose->t_s * 1e6));
  ++a->clouds;
  a->points += points;
  a->recent_points.push_back(points);
  if (a->recent_points.size() > a->read_back)
    a->recent_points.pop_front();
  for (double d : distances)
    a->distances.add(d);
  if (a->problem.empty())
    a->problem = problem;
  return GST_PAD_PROBE_OK;
}

// When a cloud enters the encoder: the start of the codec and transport latency.
GstPadProbeReturn on_encoder_in(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* a = static_cast<SiteA*>(data);
  const GstBuffer* buffer = GST_PAD_PROBE_INFO_BUFFER(info);
  std::lock_guard<std::mutex> g(a->lock);
  a->encoder_in_ns[GST_BUFFER_PTS(buffer)] = monotonic_ns();
  return GST_PAD_PROBE_OK;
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

// Throws core::Error for a key file path a description cannot hold.
std::string launch_line(const Options& o, const fs::path& clouds, const fs::path& rig) {
  const int w = o.width, h = o.width * 3 / 4;
  const gst::SrtpLink link = site_link(o);
  const std::string p = std::to_string(o.port);
  // The clock paces the fused clouds at 15 frames/s at most (the sources are not live, so that
  // every frame has all 12 clusters however long the depth takes).
  std::string launch =
      "tifuse name=fuse ! clocksync name=pace ! tee name=t"
      " t. ! queue ! tiplyenc ! multifilesink name=plysink max-files=" +
      std::to_string(o.keep_clouds) +
      " location=" + quote_arg((clouds / "cloud-%04d.ply").string()) +
      " t. ! queue ! tiskelenc name=enc post-messages=true residual-level=" +
      std::to_string(o.residual_level) + " bitrate=" + std::to_string(o.bitrate_kbps) +
      " key-frame-interval=" + std::to_string(o.key_interval) +
      (o.real ? " start=calibration-pose calibration-pose=" + o.start_pose : "") +
      " ! rtptiskelpay name=pay";
  if (o.rtx)
    launch +=
        " ! rtprtxsend max-size-packets=1000 max-size-time=2000 "
        "payload-type-map=\"application/x-rtp-pt-map,96=(uint)97\"";
  launch +=
      " ! rb.send_rtp_sink_0 rtpbin name=rb rtp-profile=avpf"
      " rb.send_rtp_src_0 ! " +
      gst::srtp_protect_step(link, "srtp-out") +
      "udpsink name=rtpsink host=127.0.0.1 sync=false port=" + p + " rb.send_rtcp_src_0 ! " +
      gst::srtp_protect_step(link, "srtcp-out") +
      "udpsink host=127.0.0.1 sync=false async=false port=" + std::to_string(o.port + 1) +
      " udpsrc port=" + std::to_string(o.port + 5) + " caps=" + gst::rtp_media_type(link, true) +
      " ! " + gst::srtp_unprotect_step(link, "srtcp-in") +
      "rb.recv_rtcp_sink_0"
      " t. ! queue ! gdppay ! tcpclientsink name=tcpsink host=127.0.0.1 sync=false port=" +
      std::to_string(o.port + 10);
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
    launch += " start-pose=" + o.start_pose;
    if (o.real)
      launch += " calibration=" + quote_arg(o.calibration.string());
    if (o.truth)
      launch += " output=rgbd ! video/x-ti-rgbd";
    else
      launch += " ! video/x-ti-cluster";
    launch += ",width=" + std::to_string(w) + ",height=" + std::to_string(h);
    if (!o.truth)
      launch += " ! titrinocular name=depth" + n + " learn-frames=" + std::to_string(kEmptyFrames);
    launch += " ! queue ! fuse.sink_" + n;
  }
  return launch;
}

// The end of the data: when the PLY files, the RTP packets and the originals have all reached
// their sinks. The pipeline's own EOS also waits for the RTCP sink, which gets its EOS only after
// rtpsession has sent its BYE, and that does not always happen while site B still sends reports.
struct DataSinks {
  std::mutex lock;
  int ended = 0;
  GstBus* bus = nullptr;
};

GstPadProbeReturn on_sink_event(GstPad* pad, GstPadProbeInfo* info, gpointer data) {
  if (GST_EVENT_TYPE(GST_PAD_PROBE_INFO_EVENT(info)) != GST_EVENT_EOS)
    return GST_PAD_PROBE_OK;
  auto* d = static_cast<DataSinks*>(data);
  std::lock_guard<std::mutex> g(d->lock);
  if (++d->ended == 3)
    gst_bus_post(d->bus, gst_message_new_application(GST_OBJECT(pad),
                                                     gst_structure_new_empty("ti-demo-data-sent")));
  return GST_PAD_PROBE_OK;
}

void report(FILE* out, const std::string& line) {
  if (!out)
    return;
  std::fputs(line.c_str(), out);
  std::fputc('\n', out);
  std::fflush(out);
}

}  // namespace

std::unique_ptr<studio::Performer> make_performer(const Options& o, std::string* description) {
  studio::StudioSettings settings;
  settings.motion_path = o.motion;
  if (!o.body.empty())
    settings.body = o.body;
  settings.start_pose =
      studio::calibration_pose_from_name(o.start_pose).value_or(studio::CalibrationPose::kNone);
  const studio::SharedBody body = studio::shared_body(settings.body);
  const studio::Performance performance = studio::make_performance(settings, *body.skeleton);
  if (description)
    *description = performance.description;
  return std::make_unique<studio::Performer>(*body.skeleton, body.body, performance.motion);
}

// Long as one piece: site A's run in order (studio, pipeline, run, the files read back).
int run_site_a(const Options& o) {
  FILE* out = o.report_fd >= 0 ? fdopen(o.report_fd, "w") : nullptr;
  const fs::path clouds = o.out / "clouds";
  const fs::path rig = o.out / "rig.yaml";
  std::error_code ec;
  fs::create_directories(clouds, ec);
  for (const auto& e : fs::directory_iterator(clouds, ec))
    if (e.path().extension() == ".ply")
      fs::remove(e.path(), ec);
  fs::remove(rig, ec);  // the studio writes the rig it renders with

  // The performer as the studio animates it, for the true surface of every frame.
  SiteA a;
  if (o.keep_clouds > 0)
    a.read_back = std::min(kReadBack, std::size_t(o.keep_clouds));
  try {
    std::string motion;
    a.performer = make_performer(o, &motion);
    std::printf(
        "site A: synthetic studio, %d clusters at %dx%d, %d frames at up to %d frames/s after "
        "%d of the empty studio\n  motion: %s\n  body: %s\n  depth: %s\n",
        kClusters, o.width, o.width * 3 / 4, o.frames, kFrameRate, kEmptyFrames, motion.c_str(),
        o.body.empty() ? studio::StudioSettings().body.c_str() : o.body.c_str(),
        o.truth ? "the studio's ground truth" : "titrinocular (trinocular stereo)");
    if (o.real)
      std::printf(
          "  as a real rig: the calibration of %s, the skeleton measured from the "
          "performer's %s\n",
          o.calibration.c_str(), o.start_pose.c_str());
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "site A: %s\n", e.what());
    return 1;
  }

  std::string line;
  try {
    line = launch_line(o, clouds, rig);
  } catch (const core::Error& e) {
    std::fprintf(stderr, "site A: %s\n", e.what());
    return 1;
  }
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(line.c_str(), &err);
  if (!pipeline || err) {
    std::fprintf(stderr, "site A: cannot build the pipeline: %s\n", err ? err->message : "?");
    return 1;
  }
  // SIGHUP (site B passes its own on): the key file read again, a roll-over.
  std::optional<HangupWatcher> hangup;
  hangup.emplace([pipeline] {
    std::printf("site A: SIGHUP: reading the key file again\n");
    std::fflush(stdout);
    reload_keys(pipeline);
  });
  GstElement* fuse = gst_bin_get_by_name(GST_BIN(pipeline), "fuse");
  GstPad* pad = gst_element_get_static_pad(fuse, "src");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, on_fused, &a, nullptr);
  gst_object_unref(pad);
  GstElement* enc = gst_bin_get_by_name(GST_BIN(pipeline), "enc");
  pad = gst_element_get_static_pad(enc, "sink");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_BUFFER, on_encoder_in, &a, nullptr);
  gst_object_unref(pad);

  GstBus* bus = gst_element_get_bus(pipeline);
  DataSinks sinks;
  sinks.bus = bus;
  for (const char* name : {"plysink", "rtpsink", "tcpsink"}) {
    GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline), name);
    GstPad* sink_pad = gst_element_get_static_pad(sink, "sink");
    gst_pad_add_probe(sink_pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_sink_event, &sinks,
                      nullptr);
    gst_object_unref(sink_pad);
    gst_object_unref(sink);
  }
  const auto start = std::chrono::steady_clock::now();
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  int coded = 0, key_frames = 0;
  GstMessage* msg = nullptr;
  for (;;) {
    msg = gst_bus_timed_pop_filtered(bus, GST_CLOCK_TIME_NONE,
                                     GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR |
                                                    GST_MESSAGE_ELEMENT | GST_MESSAGE_APPLICATION));
    if (GST_MESSAGE_TYPE(msg) != GST_MESSAGE_ELEMENT)
      break;
    const GstStructure* st = gst_message_get_structure(msg);
    if (gst_structure_has_name(st, "ti-skelenc")) {
      guint64 bytes = 0, points = 0, running = 0;
      guint number = 0;
      gboolean key = FALSE;
      gst_structure_get_uint64(st, "bytes", &bytes);
      gst_structure_get_uint64(st, "input-points", &points);
      gst_structure_get_uint64(st, "timestamp", &running);
      gst_structure_get_uint(st, "frame-number", &number);
      gst_structure_get_boolean(st, "key", &key);
      std::int64_t in_ns = 0;
      {
        std::lock_guard<std::mutex> g(a.lock);
        auto it = a.encoder_in_ns.find(running);
        if (it != a.encoder_in_ns.end()) {
          in_ns = it->second;
          a.encoder_in_ns.erase(a.encoder_in_ns.begin(), std::next(it));
        }
      }
      ++coded;
      key_frames += key;
      report(out, "frame " + std::to_string(number) + " " + (key ? "1" : "0") + " " +
                      std::to_string(bytes) + " " + std::to_string(points) + " " +
                      std::to_string(in_ns));
    }
    gst_message_unref(msg);
  }
  bool ok = true;
  if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gchar* debug = nullptr;
    gst_message_parse_error(msg, &e, &debug);
    std::fprintf(stderr, "site A: error from %s: %s\n  %s\n", GST_OBJECT_NAME(msg->src), e->message,
                 debug ? debug : "");
    g_error_free(e);
    g_free(debug);
    ok = false;
  }
  gst_message_unref(msg);
  gst_object_unref(bus);
  report(out, "end " + std::to_string(coded));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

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
  const double track_ms = stat_double(enc, "mean-track-ms"),
               encode_ms = stat_double(enc, "mean-encode-ms");
  gst_object_unref(enc);
  const double fuse_ms = stat_double(fuse, "cpu-ms-mean");
  const double clusters_mean = stat_double(fuse, "clusters-mean");
  gst_object_unref(fuse);
  const std::string link_line = link_statistics(pipeline);
  hangup.reset();  // no roll-over while the pipeline goes
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  if (out)
    std::fclose(out);
  if (!ok)
    return 1;
  if (!a.problem.empty()) {
    std::fprintf(stderr, "site A: cannot measure a cloud: %s\n", a.problem.c_str());
    return 1;
  }

  // The files: one per performer frame (the last --keep-clouds of them), each there; the last
  // kReadBack read back, each a valid PLY with the cluster of every point, as many points as were
  // fused.
  const int first_file = o.keep_clouds > 0 ? std::max(0, o.frames - o.keep_clouds) : 0;
  const int expected_files = o.frames - first_file;
  const int expected_read = std::min(expected_files, int(a.read_back));
  std::size_t recent_points = 0;
  for (std::size_t p : a.recent_points)
    recent_points += p;
  int files = 0, read = 0;
  std::size_t file_points = 0, min_clusters = kClusters;
  for (int f = first_file; f < o.frames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "cloud-%04d.ply", f);
    if (f < o.frames - expected_read) {
      files += fs::file_size(clouds / name, ec) > 0 && !ec;
      continue;
    }
    try {
      const std::string bytes = io::read_file(clouds / name, "cloud");
      const io::PlyReadResult r =
          io::read_ply({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, true);
      if (r.status != io::PlyStatus::kComplete || !r.cloud.has_cluster())
        continue;
      ++files;
      ++read;
      file_points += r.cloud.size();
      std::vector<bool> seen(256);
      std::size_t n = 0;
      for (std::size_t i = 0; i < r.cloud.size(); ++i)
        if (!seen[r.cloud.cluster(i)]) {
          seen[r.cloud.cluster(i)] = true;
          ++n;
        }
      min_clusters = std::min(min_clusters, n);
    } catch (const core::Error&) {
    }
  }
  metrics::DistanceSummary d = metrics::summarise_distances(a.distances.kept_m);
  d.count = a.distances.seen;
  d.above_1cm = a.distances.above_1cm;
  d.mean_m = d.count ? a.distances.sum_m / double(d.count) : 0.0;
  const double per_cloud = a.clouds ? double(a.points) / a.clouds : 0.0;
  std::printf(
      "site A: %d clouds from %d clusters in %.2f s (%.1f frames/s including the %d learning "
      "frames), %d coded (%d key frames)\n",
      a.clouds, kClusters, seconds, (a.clouds + kEmptyFrames) / seconds, kEmptyFrames, coded,
      key_frames);
  std::printf("  points per cloud: %.0f on average (%.1f clusters per fused frame)\n", per_cloud,
              clusters_mean);
  if (o.truth)
    std::printf(
        "  CPU per frame: render %.2f ms per cluster (true depth: no stereo), fusion %.2f ms for "
        "all clusters, tracking %.2f ms, coding %.2f ms\n",
        render_ms, fuse_ms, track_ms, encode_ms);
  else
    std::printf(
        "  CPU per frame: render %.2f ms per cluster, depth %.2f ms per cluster, fusion %.2f ms "
        "for all clusters, tracking %.2f ms, coding %.2f ms\n",
        render_ms, depth_ms, fuse_ms, track_ms, encode_ms);
  std::printf(
      "  distance to the true surface (1 in %zu points): median %.1f mm, mean %.1f mm, 95th "
      "percentile %.1f mm; %.1f %% of the points within 1 cm\n",
      kDistanceStride, d.median_m * 1e3, d.mean_m * 1e3, d.p95_m * 1e3,
      d.count ? 100.0 * double(d.count - d.above_1cm) / double(d.count) : 0.0);
  std::printf(
      "  point clouds: %s/cloud-%04d.ply .. cloud-%04d.ply (%d files; the last %d read back, %zu "
      "points)\n",
      clouds.string().c_str(), first_file, o.frames - 1, files, read, file_points);
  std::printf("  rig file: %s (%s)\n", rig.string().c_str(),
              fs::exists(rig) ? "written by the studio" : "MISSING");
  if (!link_line.empty())
    std::printf("  site link, site B's RTCP: %s\n", link_line.c_str());
  std::fflush(stdout);
  const bool good = files == expected_files && read == expected_read && a.clouds == o.frames &&
                    coded == o.frames && file_points == recent_points && per_cloud > 1000 &&
                    min_clusters == std::size_t(kClusters) && fs::exists(rig);
  if (!good) {
    std::fprintf(stderr,
                 "site A: the output is incomplete (%d of %d files, %d of %d read back, %d coded, "
                 "%zu of %zu points, at least %zu clusters per cloud)\n",
                 files, expected_files, read, expected_read, coded, file_points, recent_points,
                 min_clusters);
    return 1;
  }
  return 0;
}

}  // namespace ti::demo
