// Site B of the main job (pipelines/ti-demo.cpp): it receives site A's stream, decodes it,
// pairs every decoded cloud with its original, measures and shows the pairs, and reports.
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "gst/pose_meta.h"
#include "gst/rtp_receiver.h"
#include "gst/studio_pose.h"
#include "studio/cluster_renderer.h"
#include "studio/performer.h"
#include "ti-demo-key.h"
#include "ti-demo-report.h"
#include "ti-demo-site-b.h"
#include "ti-demo.h"

extern char** environ;

namespace fs = std::filesystem;

namespace ti::demo {
namespace {

// Site A's start (the body, the studio's first frames, the depth's background) takes seconds; after
// that it reports a frame at least every second or so.
constexpr std::int64_t kStallNs = 60'000'000'000;

// The original of frame n gets the performer's true surface at its time (site A put the time in
// OFFSET_END, in microseconds) when frame n is one measured for fidelity: the first paired
// frame and every fidelity_every-th frame after. Called under b->lock.
void attach_true_surface(SiteB* b, std::uint64_t n, GstBuffer* buffer) {
  const int every = b->options.fidelity_every;
  if (!b->performer || every <= 0 || (b->surfaces > 0 && n % std::uint64_t(every) != 0) ||
      GST_BUFFER_OFFSET_END(buffer) == GST_BUFFER_OFFSET_NONE)
    return;
  const double t_s = double(GST_BUFFER_OFFSET_END(buffer)) * 1e-6;
  studio::PosedBody posed = b->performer->pose(t_s);
  auto rgb = studio::light_body(b->performer->body(), posed, studio::Lighting::studio()).rgb;
  gst::add_pose_meta(buffer,
                     gst::pose_sample(std::move(posed), std::move(rgb), nullptr, b->triangles));
  ++b->surfaces;
}

// Whether the measurement takes another pair: fewer than kMeasureBacklog wait at its inputs.
bool measurement_has_room(SiteB* b) {
  return gst_app_src_get_current_level_buffers(b->original_src) < kMeasureBacklog &&
         gst_app_src_get_current_level_buffers(b->decoded_src) < kMeasureBacklog;
}

// A decoded frame (and its original, if any) left out of the measurement. Called under b->lock.
void leave_out(SiteB* b, GstSample* decoded, GstSample* original = nullptr) {
  gst_sample_unref(decoded);
  if (original)
    gst_sample_unref(original);
  ++b->not_measured;
}

// Frame n's pair to the measurement, or left out when the measurement is behind. Called under
// b->lock.
void push_pair(SiteB* b, std::uint64_t n, GstSample* original, GstSample* decoded) {
  if (!measurement_has_room(b)) {
    leave_out(b, decoded, original);
    return;
  }
  const GstClockTime pts = gst_util_uint64_scale(n, GST_SECOND, kFrameRate);
  const GstClockTime duration = GST_SECOND / kFrameRate;
  struct Side {
    GstAppSrc* src;
    GstSample* sample;
    bool* caps_set;
  };
  for (const Side& s : {Side{b->original_src, original, &b->original_caps_set},
                        Side{b->decoded_src, decoded, &b->decoded_caps_set}}) {
    if (!*s.caps_set) {
      gst_app_src_set_caps(s.src, gst_sample_get_caps(s.sample));
      *s.caps_set = true;
    }
    GstBuffer* buffer = gst_buffer_copy(gst_sample_get_buffer(s.sample));
    if (s.src == b->original_src)
      attach_true_surface(b, n, buffer);
    GST_BUFFER_PTS(buffer) = pts;
    GST_BUFFER_DTS(buffer) = GST_CLOCK_TIME_NONE;
    GST_BUFFER_DURATION(buffer) = duration;
    GST_BUFFER_FLAG_UNSET(buffer, GST_BUFFER_FLAG_DISCONT);
    gst_app_src_push_buffer(s.src, buffer);
    gst_sample_unref(s.sample);
  }
  ++b->paired;
}

// The original clouds arrive in order over TCP; the decoded ones in order over RTP, some of them
// missing when packets were lost for good. A pair goes to the measurement pipeline on the
// timeline of the frame numbers. Either half waits at most kPairWindow frames for the other.
GstFlowReturn on_original(GstAppSink* sink, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  GstSample* sample = gst_app_sink_pull_sample(sink);
  if (!sample)
    return GST_FLOW_EOS;
  const std::uint64_t n = GST_BUFFER_OFFSET(gst_sample_get_buffer(sample));
  std::lock_guard<std::mutex> g(b->lock);
  ++b->originals_received;
  // Decoded frames before this one wait for originals that will not come.
  while (!b->decoded.empty() && b->decoded.begin()->first < n) {
    leave_out(b, b->decoded.begin()->second);
    b->decoded.erase(b->decoded.begin());
  }
  auto d = b->decoded.find(n);
  if (d != b->decoded.end()) {
    push_pair(b, n, sample, d->second);
    b->decoded.erase(d);
  } else {
    b->originals.emplace(n, sample);
    // Its decoded frame, should it still come, is then left out.
    if (b->originals.size() > kPairWindow) {
      gst_sample_unref(b->originals.begin()->second);
      b->originals.erase(b->originals.begin());
    }
  }
  return GST_FLOW_OK;
}

GstFlowReturn on_decoded(GstAppSink* sink, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  GstSample* sample = gst_app_sink_pull_sample(sink);
  if (!sample)
    return GST_FLOW_EOS;
  const std::int64_t now = monotonic_ns();
  const std::uint64_t n = GST_BUFFER_OFFSET(gst_sample_get_buffer(sample));
  std::lock_guard<std::mutex> g(b->lock);
  ++b->decoded_received;
  b->last_decoded_ns = now;
  b->second.decoded.push_back({n, now});
  // Frames between the last one decoded and this one are lost (the decoder's output is in order).
  if (std::int64_t(n) > b->last_decoded + 1) {
    const std::uint64_t gap = n - std::uint64_t(b->last_decoded + 1);
    b->longest_gap = std::max(b->longest_gap, gap);
    b->lost += gap;
  }
  b->last_decoded = std::max(b->last_decoded, std::int64_t(n));
  // The originals of frames before this one are not needed any more.
  while (!b->originals.empty() && b->originals.begin()->first < n) {
    gst_sample_unref(b->originals.begin()->second);
    b->originals.erase(b->originals.begin());
  }
  auto o = b->originals.find(n);
  if (o != b->originals.end()) {
    push_pair(b, n, o->second, sample);
    b->originals.erase(o);
  } else {
    b->decoded.emplace(n, sample);
    if (b->decoded.size() > kPairWindow) {
      leave_out(b, b->decoded.begin()->second);
      b->decoded.erase(b->decoded.begin());
    }
  }
  return GST_FLOW_OK;
}

void on_originals_eos(GstAppSink*, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  std::lock_guard<std::mutex> g(b->lock);
  b->originals_ended = true;
}

// Site B's receiving pipeline: the RTP receiver (lib/gst/rtp_receiver.h), the depayloader and
// the decoder, and the originals over TCP.
GstElement* receiver_pipeline(const Options& o) {
  ti::gst::RtpReceiverSettings settings;
  settings.port = o.port;
  settings.latency_ms = o.latency_ms;
  settings.retransmission = o.rtx;
  settings.drop_probability = o.loss;
  settings.link = site_link(o);
  std::string error;
  GstElement* rtp = ti::gst::make_rtp_receiver(settings, error);
  if (!rtp) {
    std::fprintf(stderr, "ti-demo: site B cannot receive: %s\n", error.c_str());
    return nullptr;
  }
  GstElement* pipeline = gst_pipeline_new("site-b");
  gst_bin_add(GST_BIN(pipeline), rtp);
  const std::string decode =
      "rtptiskeldepay name=depay ! queue leaky=downstream max-size-buffers=30 "
      "max-size-bytes=4194304 max-size-time=0 ! tiskeldec name=dec max-errors=-1 ! "
      "appsink name=decoded "
      "sync=false";
  const std::string originals = "tcpserversrc host=127.0.0.1 port=" + std::to_string(o.port + 10) +
                                " ! gdpdepay ! appsink name=originals sync=false";
  GstElement* parts[2] = {};
  int i = 0;
  for (const std::string& d : {decode, originals}) {
    GError* err = nullptr;
    parts[i] = gst_parse_bin_from_description(d.c_str(), TRUE, &err);
    if (!parts[i] || err) {
      std::fprintf(stderr, "ti-demo: cannot build site B's '%s': %s\n", d.c_str(),
                   err ? err->message : "?");
      if (err)
        g_error_free(err);
      gst_object_unref(pipeline);
      return nullptr;
    }
    gst_bin_add(GST_BIN(pipeline), parts[i++]);
  }
  if (!gst_element_link(rtp, parts[0])) {
    std::fprintf(stderr, "ti-demo: cannot link site B's receiver to the depayloader\n");
    gst_object_unref(pipeline);
    return nullptr;
  }
  return pipeline;
}

bool have_element(const char* name) {
  GstElementFactory* f = gst_element_factory_find(name);
  if (f)
    gst_object_unref(f);
  return f != nullptr;
}

// The window's sink for the display there is: waylandsink on Wayland, ximagesink (or
// glimagesink) on X11, named rather than left to autovideosink, which on some machines tries
// DirectFB first and crashes in it. Empty without a display or a sink for it.
std::string window_sink() {
  const char* w = std::getenv("WAYLAND_DISPLAY");
  if (w && *w && have_element("waylandsink"))
    return "waylandsink";
  const char* x = std::getenv("DISPLAY");
  if (x && *x)
    for (const char* sink : {"ximagesink", "glimagesink"})
      if (have_element(sink))
        return sink;
  return "";
}

// The measurement: its inputs unbounded in themselves but kept short by push_pair, its queues
// bounded to kMeasureQueue frames, so that a slow measurement holds up its input, and push_pair
// leaves frames out.
std::string measure_line(const fs::path& video, const std::string& window) {
  const std::string queue = "queue max-size-buffers=" + std::to_string(kMeasureQueue) +
                            " max-size-bytes=0 max-size-time=0";
  std::ostringstream s;
  s << "appsrc name=original format=time max-bytes=0 ! tee name=ot"
    << " appsrc name=decoded format=time max-bytes=0 ! tee name=dt"
    << " ticompare name=cmp geometry=false fidelity=true ! fakesink sync=false"
    << " ot. ! " << queue << " ! cmp.reference dt. ! " << queue << " ! cmp.test"
    << " compositor name=mix sink_1::xpos=" << kViewWidth
    << " ! video/x-raw,width=" << 2 * kViewWidth << ",height=" << kViewHeight
    << " ! videoconvert ! tee name=vt"
    << " ot. ! " << queue << " ! tirender width=" << kViewWidth << " height=" << kViewHeight
    << " ! mix.sink_0"
    << " dt. ! " << queue << " ! tirender show-skeleton=true width=" << kViewWidth
    << " height=" << kViewHeight << " ! mix.sink_1"
    << " vt. ! " << queue
    << " ! x264enc speed-preset=ultrafast tune=zerolatency key-int-max=30 ! mp4mux !"
    << " filesink location=\"" << video.string() << "\"";
  if (!window.empty())
    s << " vt. ! queue leaky=downstream max-size-buffers=2 ! videoconvert ! " << window
      << " sync=false";
  return s.str();
}

void fail(SiteB* b, const std::string& what) {
  if (b->error.empty())
    b->error = what;
  b->ok = false;
  g_main_loop_quit(b->loop);
}

void count_discarded(SiteB* b);

gboolean on_bus(GstBus*, GstMessage* msg, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  switch (GST_MESSAGE_TYPE(msg)) {
    case GST_MESSAGE_ERROR: {
      GError* e = nullptr;
      gchar* debug = nullptr;
      gst_message_parse_error(msg, &e, &debug);
      fail(b, std::string("error from ") + GST_OBJECT_NAME(msg->src) + ": " + e->message +
                  (debug ? std::string("\n  ") + debug : std::string()));
      g_error_free(e);
      g_free(debug);
      break;
    }
    case GST_MESSAGE_WARNING: {
      GError* e = nullptr;
      gst_message_parse_warning(msg, &e, nullptr);
      std::fprintf(stderr, "site B: warning from %s: %s\n", GST_OBJECT_NAME(msg->src), e->message);
      g_error_free(e);
      break;
    }
    case GST_MESSAGE_EOS:
      // The run is over when the measurement has ended and site A has exited.
      if (GST_MESSAGE_SRC(msg) == GST_OBJECT(b->measure)) {
        b->measure_done = true;
        count_discarded(b);
        if (b->site_a_exited)
          g_main_loop_quit(b->loop);
      }
      break;
    case GST_MESSAGE_ELEMENT: {
      const GstStructure* st = gst_message_get_structure(msg);
      double psnr = 0, fg = 0;
      if (gst_structure_has_name(st, "ti-compare") &&
          gst_structure_get_double(st, "psnr-db", &psnr) &&
          gst_structure_get_double(st, "foreground-psnr-db", &fg) && std::isfinite(psnr)) {
        b->psnrs_db.push_back(psnr);
        b->foreground_psnrs_db.push_back(fg);
        const std::size_t measured = b->fidelity.psnr_db.size();
        b->fidelity.add(st, "");
        b->captured_fidelity.add(st, "reference-");
        std::lock_guard<std::mutex> g(b->lock);
        b->second.psnr_db.push_back(psnr);
        if (b->fidelity.psnr_db.size() > measured &&
            b->captured_fidelity.psnr_db.size() > measured) {
          b->second.fidelity_db.push_back(b->fidelity.psnr_db.back());
          b->second.captured_fidelity_db.push_back(b->captured_fidelity.psnr_db.back());
        }
      }
      break;
    }
    default:
      break;
  }
  return TRUE;
}

void finish_when_all_in(SiteB* b, std::int64_t now);

// Site A's report lines (ti-demo.h).
gboolean on_report(GIOChannel* channel, GIOCondition, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  char chunk[4096];
  const ssize_t got = read(g_io_channel_unix_get_fd(channel), chunk, sizeof chunk);
  if (got > 0)
    b->report_buffer.append(chunk, std::size_t(got));
  std::size_t eol;
  while ((eol = b->report_buffer.find('\n')) != std::string::npos) {
    std::istringstream line(b->report_buffer.substr(0, eol));
    b->report_buffer.erase(0, eol + 1);
    std::string what;
    line >> what;
    if (what == "frame") {
      std::uint64_t n = 0;
      int key = 0;
      Coded c;
      line >> n >> key >> c.bytes >> c.points >> c.in_ns;
      c.key = key != 0;
      b->coded[n] = c;
      CodedTotals& t = b->coded_totals;
      ++t.frames;
      t.keys += c.key;
      t.bytes += double(c.bytes);
      t.raw_bytes += 15.0 * double(c.points);
      t.last_in_ns = c.in_ns;
    } else if (what == "end") {
      line >> b->coded_total;
      // Site A has sent everything; what is still on its way gets two seconds.
      b->finish_deadline_ns = monotonic_ns() + 2'000'000'000;
      finish_when_all_in(b, monotonic_ns());
    }
    b->last_report_ns = monotonic_ns();
  }
  return got > 0 || (got < 0 && errno == EINTR) ? G_SOURCE_CONTINUE : G_SOURCE_REMOVE;
}

// Once the measurement's input has ended and site A has exited, nothing waits for the pairs
// still queued in the measurement: they are dropped as they leave its queues.
void discard_backlog(SiteB* b) {
  if (b->finishing && b->site_a_exited && !b->measure_done)
    b->discarding = true;
}

void finish(SiteB* b) {
  b->finishing = true;
  gst_app_src_end_of_stream(b->original_src);
  gst_app_src_end_of_stream(b->decoded_src);
  discard_backlog(b);
}

// A buffer leaving one of the measurement's queues: dropped once the backlog is discarded.
GstPadProbeReturn on_measure_queue(GstPad*, GstPadProbeInfo*, gpointer data) {
  return static_cast<SiteB*>(data)->discarding ? GST_PAD_PROBE_DROP : GST_PAD_PROBE_OK;
}

// The measurement has ended: the pairs dropped from its backlog (pushed, never measured) are
// left out like the others.
void count_discarded(SiteB* b) {
  std::lock_guard<std::mutex> g(b->lock);
  if (!b->discarding || b->paired <= b->psnrs_db.size())
    return;
  const std::uint64_t dropped = b->paired - b->psnrs_db.size();
  b->paired -= dropped;
  b->not_measured += dropped;
}

// Once site A has sent everything (its "end" line) or exited: the measurement ends when every
// frame it coded has been decoded or is known lost, or at the deadline. It drains while site A
// still reads back its files; what is left when site A has exited is dropped (discard_backlog).
void finish_when_all_in(SiteB* b, std::int64_t now) {
  if (b->finishing || (!b->site_a_exited && b->coded_total < 0))
    return;
  bool all_in;
  {
    std::lock_guard<std::mutex> g(b->lock);
    all_in = b->originals_ended && b->coded_total >= 0 &&
             std::int64_t(b->decoded_received + b->lost) >= b->coded_total;
  }
  if (all_in || now > b->finish_deadline_ns)
    finish(b);
}

void on_site_a_exit(GPid, gint status, gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  b->site_a_pid = 0;  // no SIGHUP to a process that may reuse its number
  b->site_a_exited = true;
  b->site_a_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  // Whatever is still on its way gets two seconds.
  const std::int64_t now = monotonic_ns();
  if (b->coded_total < 0)
    b->finish_deadline_ns = now + 2'000'000'000;
  if (b->site_a_status != 0)
    fail(b, "site A failed (exit status " + std::to_string(b->site_a_status) + ")");
  else if (b->measure_done)
    g_main_loop_quit(b->loop);
  else {
    finish_when_all_in(b, now);
    discard_backlog(b);
  }
}

// Once a second: the line of statistics, and whether the run is over.
gboolean on_second(gpointer data) {
  auto* b = static_cast<SiteB*>(data);
  Second s;
  Totals totals;
  {
    std::lock_guard<std::mutex> g(b->lock);
    std::swap(s, b->second);
    totals = {b->decoded_received, b->lost, b->originals_received, b->not_measured};
  }
  ++b->seconds;
  print_second(*b, s, totals);
  // Site A reports every frame it codes: a long silence means that it, or the network, is stuck.
  const std::int64_t now = monotonic_ns();
  if (!b->site_a_exited && now - std::max(b->last_report_ns, b->start_ns) > kStallNs) {
    fail(b, "site A has coded nothing for " + std::to_string(kStallNs / 1'000'000'000) + " s");
    return G_SOURCE_REMOVE;
  }
  finish_when_all_in(b, now);
  return G_SOURCE_CONTINUE;
}

bool start_site_a(SiteB* b, const char* self, GPid& pid, int& report_fd) {
  int fds[2];
  if (pipe(fds) != 0)
    return false;
  std::vector<std::string> args = site_a_arguments(b->options);
  args.insert(args.begin(), self);
  args.insert(args.end(), {"--report-fd", "3"});
  std::vector<char*> argv;
  for (std::string& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 3);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  pid_t child_pid = 0;
  const int r = posix_spawn(&child_pid, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (r != 0) {
    close(fds[0]);
    return false;
  }
  pid = child_pid;
  b->site_a_pid = child_pid;
  report_fd = fds[0];
  return true;
}

GstElement* launch(const std::string& line, const char* what) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(line.c_str(), &err);
  if (!p || err) {
    std::fprintf(stderr, "ti-demo: cannot build the %s pipeline: %s\n", what,
                 err ? err->message : "?");
    if (err)
      g_error_free(err);
    if (p)
      gst_object_unref(p);
    return nullptr;
  }
  return p;
}

// --real: the calibration from the studio's rendered board capture, made once by ti-calibrate
// (beside this program) into OUT/calibration/rig.yaml and reused afterwards.
bool ensure_calibration(Options& o) {
  if (!o.real)
    return true;
  std::error_code ec;
  if (o.calibration.empty())
    o.calibration = o.out / "calibration" / "rig.yaml";
  if (fs::exists(o.calibration, ec)) {
    std::printf("ti-demo: the studio as a real rig, calibrated by %s\n", o.calibration.c_str());
    return true;
  }
  fs::create_directories(o.calibration.parent_path(), ec);
  const fs::path tool = fs::read_symlink("/proc/self/exe", ec).parent_path() / "ti-calibrate";
  std::printf(
      "ti-demo: calibrating the studio from its rendered board capture (%s; a few "
      "minutes, once)\n",
      tool.c_str());
  std::fflush(stdout);
  std::vector<std::string> args = {tool.string(), "--studio",
                                   "--width",     std::to_string(o.width),
                                   "--seed",      std::to_string(o.seed),
                                   "--out",       o.calibration.string()};
  std::vector<char*> argv;
  for (std::string& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  int status = 0;
  if (posix_spawn(&pid, tool.c_str(), nullptr, nullptr, argv.data(), environ) != 0 ||
      waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "ti-demo: the calibration failed (%s)\n", tool.c_str());
    return false;
  }
  return true;
}

// A probe on every queue's output in the measurement (on_measure_queue).
void watch_measure_queues(SiteB& b) {
  GstIterator* it = gst_bin_iterate_recurse(GST_BIN(b.measure));
  GValue item = G_VALUE_INIT;
  while (gst_iterator_next(it, &item) == GST_ITERATOR_OK) {
    auto* e = GST_ELEMENT(g_value_get_object(&item));
    GstElementFactory* f = gst_element_get_factory(e);
    if (f && std::string_view(GST_OBJECT_NAME(f)) == "queue") {
      GstPad* src = gst_element_get_static_pad(e, "src");
      gst_pad_add_probe(src, GST_PAD_PROBE_TYPE_BUFFER, on_measure_queue, &b, nullptr);
      gst_object_unref(src);
    }
    g_value_reset(&item);
  }
  g_value_unset(&item);
  gst_iterator_free(it);
}

// Site B's pipelines: the receiver and the measurement (writing `video`, and showing `window`,
// which it chooses), their sinks' callbacks, their bus watches and the main loop.
bool build_site_b(SiteB& b, const fs::path& video, std::string& window) {
  const Options& o = b.options;
  // --window without a display found: whatever autovideosink finds.
  window = o.window == 0 ? "" : window_sink();
  if (window.empty() && o.window == 1)
    window = "autovideosink";
  std::printf(
      "ti-demo: two sites on this machine over UDP on 127.0.0.1 (RTP port %d, RTCP %d and %d)%s; "
      "site B's jitter buffer %d ms%s\n",
      o.port, o.port + 1, o.port + 5, o.rtx ? ", lost packets sent again (RFC 4588)" : "",
      o.latency_ms,
      o.loss > 0 ? (", dropping " + std::to_string(int(std::lround(o.loss * 100))) +
                    " % of the RTP packets on purpose")
                       .c_str()
                 : "");
  std::printf("ti-demo: the site link is %s\n", b.link_description.c_str());
  b.receiver = receiver_pipeline(o);
  b.measure = launch(measure_line(video, window), "measurement");
  if (!b.receiver || !b.measure)
    return false;
  watch_measure_queues(b);
  b.loop = g_main_loop_new(nullptr, FALSE);
  struct Sink {
    const char* name;
    GstFlowReturn (*sample)(GstAppSink*, gpointer);
    void (*eos)(GstAppSink*, gpointer);
  };
  for (const Sink& s :
       {Sink{"decoded", on_decoded, nullptr}, Sink{"originals", on_original, on_originals_eos}}) {
    GstElement* sink = gst_bin_get_by_name(GST_BIN(b.receiver), s.name);
    GstAppSinkCallbacks callbacks = {};
    callbacks.new_sample = s.sample;
    callbacks.eos = s.eos;
    gst_app_sink_set_callbacks(GST_APP_SINK(sink), &callbacks, &b, nullptr);
    gst_object_unref(sink);
  }
  b.original_src = GST_APP_SRC(gst_bin_get_by_name(GST_BIN(b.measure), "original"));
  b.decoded_src = GST_APP_SRC(gst_bin_get_by_name(GST_BIN(b.measure), "decoded"));
  for (GstElement* p : {b.receiver, b.measure}) {
    GstBus* bus = gst_element_get_bus(p);
    gst_bus_add_watch(bus, on_bus, &b);
    gst_object_unref(bus);
  }
  return true;
}

// Starts the pipelines and site A and runs the main loop until the run is over, then stops site
// A if it still runs (`pid`; `reports`, its report lines). False when something would not start.
bool run_loop(SiteB& b, const char* self, const std::string& window, GPid& pid,
              GIOChannel*& reports) {
  const Options& o = b.options;
  gst_element_set_state(b.measure, GST_STATE_PLAYING);
  // The receiver listens before site A starts sending.
  if (gst_element_set_state(b.receiver, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    std::fprintf(stderr, "ti-demo: site B cannot start receiving (ports %d..%d in use?)\n", o.port,
                 o.port + 10);
    return false;
  }
  int report_fd = -1;
  if (!start_site_a(&b, self, pid, report_fd)) {
    std::fprintf(stderr, "ti-demo: cannot start site A: %s\n", std::strerror(errno));
    return false;
  }
  reports = g_io_channel_unix_new(report_fd);
  g_io_channel_set_encoding(reports, nullptr, nullptr);
  g_io_channel_set_close_on_unref(reports, TRUE);
  g_io_add_watch(reports, GIOCondition(G_IO_IN | G_IO_HUP | G_IO_ERR), on_report, &b);
  g_child_watch_add(pid, on_site_a_exit, &b);
  g_timeout_add(1000, on_second, &b);
  b.start_ns = monotonic_ns();
  std::printf("site B: receiving, decoding and measuring; site A started (process %d)%s\n",
              int(pid), window.empty() ? "" : "; the window shows original | decoded");
  std::fflush(stdout);
  g_main_loop_run(b.loop);

  if (!b.site_a_exited) {
    b.site_a_pid = 0;
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
  }
  return true;
}

// Stops site B's pipelines (the depayloader's key frame requests read first) and frees what the
// run held.
void stop_site_b(SiteB& b, GIOChannel* reports) {
  GstElement* depay = gst_bin_get_by_name(GST_BIN(b.receiver), "depay");
  GstStructure* stats = nullptr;
  g_object_get(depay, "stats", &stats, nullptr);
  if (stats) {
    gst_structure_get_uint64(stats, "key-requests", &b.key_requests);
    gst_structure_free(stats);
  }
  gst_object_unref(depay);
  b.link_statistics = link_statistics(b.receiver);
  gst_element_set_state(b.receiver, GST_STATE_NULL);
  gst_element_set_state(b.measure, GST_STATE_NULL);
  for (auto& [n, sample] : b.originals)
    gst_sample_unref(sample);
  for (auto& [n, sample] : b.decoded)
    leave_out(&b, sample);
  b.originals.clear();
  b.decoded.clear();
  gst_object_unref(b.original_src);
  gst_object_unref(b.decoded_src);
  gst_object_unref(b.receiver);
  gst_object_unref(b.measure);
  g_io_channel_unref(reports);
  g_main_loop_unref(b.loop);
}

// The run's exit code from what the summary found.
int verdict(const SiteB& b, const Summary& summary) {
  const Options& o = b.options;
  const std::size_t coded = summary.coded;
  const double freeze_ms = summary.freeze_ms;
  const std::uintmax_t video_bytes = summary.video_bytes;
  if (!b.ok) {
    std::fprintf(stderr, "ti-demo: %s\n", b.error.c_str());
    return 1;
  }
  if (o.max_freeze_ms > 0 && freeze_ms > o.max_freeze_ms) {
    std::fprintf(stderr, "ti-demo: the picture stood still for %.0f ms, more than %d ms\n",
                 freeze_ms, o.max_freeze_ms);
    return 1;
  }
  // Without loss every frame must arrive; with loss, at least some.
  const bool complete = o.loss > 0 ? b.decoded_received > 0
                                   : b.decoded_received == coded && coded == std::size_t(o.frames);
  if (!b.measure_done || !complete || b.psnrs_db.size() != b.paired || video_bytes == 0) {
    std::fprintf(stderr,
                 "ti-demo: the run is incomplete (%" G_GUINT64_FORMAT
                 " of %zu frames decoded, "
                 "%zu of %" G_GUINT64_FORMAT " measured, video %s)\n",
                 b.decoded_received, coded, b.psnrs_db.size(), b.paired,
                 video_bytes ? "written" : "missing");
    return 1;
  }
  std::printf("ok\n");
  return 0;
}

}  // namespace

int run_site_b(Options o, const char* self) {
  if (!ensure_calibration(o))
    return 1;
  RunKey key;
  if (!key.prepare(o))
    return 1;
  SiteB b;
  b.options = o;
  b.link_description = describe_link(o, key);
  if (o.fidelity_every > 0) {
    try {
      b.performer = make_performer(o, nullptr);
      b.triangles =
          std::make_shared<const std::vector<std::array<int, 3>>>(b.performer->body().triangles);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ti-demo: %s\n", e.what());
      return 1;
    }
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  const fs::path video = o.out / "side-by-side.mp4";
  fs::remove(video, ec);
  std::string window;
  if (!build_site_b(b, video, window))
    return 1;
  // SIGHUP: a key roll-over at both sites (a fresh key renewed first); site B accepts the new
  // key before site A can send with it.
  std::optional<HangupWatcher> hangup;
  hangup.emplace([&b, &key] {
    std::printf("ti-demo: SIGHUP: %s\n",
                key.fresh() ? "a new key for both sites" : "both sites read the key file again");
    std::fflush(stdout);
    if (key.fresh() && !key.renew(b.options))
      return;
    reload_keys(b.receiver);
    if (const int pid = b.site_a_pid; pid > 0)
      kill(pid, SIGHUP);
  });
  GPid pid = 0;
  GIOChannel* reports = nullptr;
  if (!run_loop(b, self, window, pid, reports))
    return 1;
  const double seconds = double(monotonic_ns() - b.start_ns) / 1e9;
  hangup.reset();  // no roll-over while the pipelines go
  stop_site_b(b, reports);
  return verdict(b, print_summary(b, seconds, video));
}

}  // namespace ti::demo
