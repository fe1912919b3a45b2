/**
 * SECTION:element-tistudiosrc
 * @title: tistudiosrc
 *
 * The synthetic studio: renders what one camera cluster of a virtual 12-cluster rig sees of a
 * moving, textured performer in a furnished room.
 *
 * There is one instance per cluster (#tistudiosrc:cluster), so the whole rig is twelve sources in
 * one pipeline; every instance renders the same pose for the same timestamp, and the same bytes
 * for the same #tistudiosrc:seed.
 *
 * Outputs (#tistudiosrc:output):
 * - `cluster`: `video/x-ti-cluster`, the reference, second and third monochrome images and the
 *   colour image, with the cluster's calibration in the caps;
 * - `rgbd`: ground truth `video/x-ti-rgbd`: the true depth of the performer (millimetres, 0 =
 *   background) and the noise-free colour, both as seen by the reference camera;
 * - `colour`: the colour camera as plain `video/x-raw,format=RGB`, for viewing.
 *
 * With #tistudiosrc:empty-frames, the stream begins with that many frames of the empty studio
 * (no pose meta, no true depth), from which a depth element learns the background.
 *
 * With #tistudiosrc:board, a calibration chessboard is carried through the room instead of the
 * performer (stood on the floor at four places, then walked around facing every cluster in turn:
 * docs/calibration.md), for ti-calibrate. With #tistudiosrc:calibration, the caps carry the
 * calibration of that rig file (for example ti-calibrate's result) instead of the studio's true
 * one, while the images are still rendered with the true rig: the studio used as a real rig is,
 * through a calibration that is only as good as it is.
 *
 * With #tistudiosrc:is-live, the source acts as a triggered camera: frame n is captured at
 * n / rate of the pipeline's running time, the same instant in every live source whatever its
 * start-up, and is delivered as soon as it is rendered; its PTS is that instant. It builds its
 * studio while it starts (READY to PAUSED), at the rig file's or the default size, so that the
 * first instant finds it ready. A source more
 * than five seconds behind its instants (one that joined a running pipeline, or a stalled
 * machine) skips to the current instant instead of rendering the backlog.
 *
 * #tistudiosrc:clock-skew and #tistudiosrc:clock-offset are test settings: the source's clock runs
 * that many parts per million fast or slow and is set that far off, so that its frame n is at
 * clock-offset + n / rate x (1 + clock-skew / 10^6) of the running time, as a free-running camera
 * with its own clock would stamp it; for testing how #tifuse matches drifting clusters to the
 * rig's capture instants.
 *
 * Image size and frame rate come from the caps (default 320x240 at 15/1) unless
 * #tistudiosrc:rig names an existing rig file, whose image size is then used. When the rig
 * file does not exist, the studio's rig is written there. Every buffer carries the true pose as
 * a TiPoseMeta (lib/gst/pose_meta.h); with #tistudiosrc:true-surface, also the performer's true
 * surface (the posed mesh with its lit colours), for ticompare's fidelity to the person.
 *
 * ## Example launch lines
 *
 * The colour camera of cluster 3 on screen:
 * |[
 * gst-launch-1.0 tistudiosrc cluster=3 output=colour num-buffers=30 ! videoconvert ! autovideosink
 * ]|
 *
 * Cluster 0's four images at 640x480, with the studio's rig written to studio.yaml:
 * |[
 * gst-launch-1.0 tistudiosrc rig=studio.yaml ! video/x-ti-cluster,width=640,height=480 ! fakesink
 * ]|
 *
 * Ground truth (true depth and colour) of a performer driven by a BVH file:
 * |[
 * gst-launch-1.0 tistudiosrc output=rgbd motion=walk.bvh ! fakesink
 * ]|
 *
 * A chessboard carried through the room for calibration, cluster 0's reference camera as PNG files:
 * |[
 * gst-launch-1.0 tistudiosrc board=9x6@0.08+0.04 num-buffers=320 ! \
 *     video/x-ti-cluster,framerate=5/1 ! ticlusterdemux name=d  d.src_ref ! queue ! pngenc ! \
 *     multifilesink location=cluster-0-reference-%06d.png
 * ]|
 *
 * Two live clusters fused, the first with a clock 20 ms ahead that runs 0.1 % fast:
 * |[
 * gst-launch-1.0 tifuse name=f ! fakesink \
 *   tistudiosrc cluster=0 output=rgbd is-live=true num-buffers=90 clock-offset=20000000 \
 *     clock-skew=1000 ! queue ! f.sink_0 \
 *   tistudiosrc cluster=1 output=rgbd is-live=true num-buffers=90 ! queue ! f.sink_1
 * ]|
 *
 * See also: #titrinocular, #tifuse, #ticlusterdemux, #tirgbdview, #ticompare
 */
#include <gst/base/gstpushsrc.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <string>

#include "capture/plane.h"
#include "core/cpu_time.h"
#include "core/error.h"
#include "element_class.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/pad_template.h"
#include "gst/plane_memory.h"
#include "gst/pose_meta.h"
#include "gst/structure_builder.h"
#include "gst/studio_pose.h"
#include "gst/timing.h"
#include "param_flags.h"
#include "property_table.h"
#include "studio/frame_clock.h"
#include "studio/source_files.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"
#include "studio_properties.h"
#include "tistudioenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_studio_src_debug);
#define GST_CAT_DEFAULT ti_studio_src_debug

#define TI_TYPE_STUDIO_SRC (ti_studio_src_get_type())
G_DECLARE_FINAL_TYPE(TiStudioSrc, ti_studio_src, TI, STUDIO_SRC, GstPushSrc)

namespace {

using ti::plugin::studio_src::kDefaultCluster;
using ti::plugin::studio_src::kDefaultIsLive;
using ti::plugin::studio_src::kDefaultOutput;
using ti::plugin::studio_src::Settings;
using ti::plugin::studio_src::studio_settings;
using ti::studio::StudioOutput;

constexpr int kDefaultWidth = 320, kDefaultHeight = 240, kDefaultFpsN = 15, kDefaultFpsD = 1;

struct Stats {
  guint64 frames = 0;
  double render_ms_total = 0;
};

// Running state, from start() to stop().
struct State {
  Settings settings;
  ti::studio::SourceStart loaded;  // the rig file's rig, calibration, board and motion
  std::unique_ptr<ti::studio::Studio> studio;
  std::shared_ptr<const ti::core::Skeleton> skeleton;
  std::shared_ptr<const std::vector<std::array<int, 3>>> triangles;  // with true-surface
  int width = 0, height = 0;
  GstVideoInfo video_info;       // output=colour: the RGB layout (rows padded to 4 bytes)
  ti::studio::FrameClock clock;  // the frames' PTS, at the negotiated frame rate
  bool first = true;             // the next frame is the stream's first (DISCONT)
};

// What caps and latency/duration queries (from any thread) need to know about the running
// state: a copy kept under the object lock.
struct Snapshot {
  bool started = false;
  TiStudioOutput output = kDefaultOutput;
  int cluster = kDefaultCluster;
  int fixed_width = 0, fixed_height = 0;  // from an existing rig file; 0 = free
  int fps_n = 0, fps_d = 1;               // once negotiated
  double duration_s = -1;                 // of a BVH motion; < 0 = endless
  int empty_frames = 0;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  Snapshot snapshot;  // guarded by the object lock
  // Touched only with streaming stopped (start, stop, seeks) or from the streaming thread.
  std::optional<State> state;
  // Live: the wait for a capture instant in progress, and whether unlock() ended waiting;
  // guarded by the object lock.
  GstClockID clock_id = nullptr;
  bool unlocked = false;
};

ti::plugin::PropertyTable<Impl> properties;
guint prop_is_live = 0;  // also told to GstBaseSrc by ti_studio_src_set_property

const char* media_type(TiStudioOutput o) {
  return o == TI_STUDIO_OUTPUT_RGBD ? ti::gst::kRgbdMediaType : ti::gst::kClusterMediaType;
}

}  // namespace

struct _TiStudioSrc {
  GstPushSrc parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiStudioSrc, ti_studio_src, GST_TYPE_PUSH_SRC)
GST_ELEMENT_REGISTER_DEFINE(tistudiosrc, "tistudiosrc", GST_RANK_NONE, TI_TYPE_STUDIO_SRC)

// The studio for images of w x h: the rig (the rig file's, else the studio's own at that size,
// written to the rig file when one is named and does not exist), its renderer and the performer.
// Throws core::Error.
static void build_studio(TiStudioSrc* self, State& st, int w, int h) {
  auto t0 = std::chrono::steady_clock::now();
  ti::core::Rig rig =
      st.loaded.rig ? *st.loaded.rig : ti::studio::make_studio_rig({.width = w, .height = h});
  if (!st.loaded.rig && !st.settings.rig.empty()) {
    ti::studio::write_rig_atomically(rig, st.settings.rig);
    GST_INFO_OBJECT(self, "wrote the studio rig to %s", st.settings.rig.c_str());
  }
  if (st.loaded.calibration)
    ti::studio::check_calibration_size(*st.loaded.calibration, st.settings.calibration,
                                       st.settings.cluster, w, h);
  st.studio = std::make_unique<ti::studio::Studio>(studio_settings(st.settings), rig,
                                                   st.loaded.performance);
  st.skeleton = std::make_shared<const ti::core::Skeleton>(st.studio->performer().skeleton());
  if (st.settings.true_surface)
    st.triangles = std::make_shared<const std::vector<std::array<int, 3>>>(
        st.studio->performer().body().triangles);
  st.width = w;
  st.height = h;
  GST_INFO_OBJECT(
      self, "cluster %d at %dx%d, %s, body of %zu triangles, ready in %.0f ms", st.settings.cluster,
      w, h, st.studio->motion_description().c_str(), st.studio->performer().body().triangles.size(),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
}

// A live source builds its studio while it starts, at the rig file's size or the default one, as
// a triggered camera is armed before the first trigger: built once the stream runs, twelve
// studios take a second or more, and the first instants' frames would all come late. set_caps()
// builds it again for another size. Not when a rig file is still to be written (set_caps()
// writes it for the size it gets); a failure here is left for set_caps() to report.
static void arm_live_source(TiStudioSrc* self, State& st, const Snapshot& snap) {
  if (!st.settings.is_live || (!st.loaded.rig && !st.settings.rig.empty()))
    return;
  try {
    build_studio(self, st, snap.fixed_width > 0 ? snap.fixed_width : kDefaultWidth,
                 snap.fixed_height > 0 ? snap.fixed_height : kDefaultHeight);
  } catch (const std::exception& e) {
    st.studio.reset();
    GST_DEBUG_OBJECT(self, "not armed before the caps: %s", e.what());
  }
}

static gboolean ti_studio_src_start(GstBaseSrc* src) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  State st;
  {
    const ti::gst::ObjectLock lock(self);
    st.settings = self->impl->settings;
    self->impl->stats = {};
  }
  // All that can fail on a setting fails the state change, with a message naming it; set_caps()
  // reuses the performance.
  try {
    st.loaded = ti::studio::load_source_start(
        studio_settings(st.settings), {st.settings.rig, st.settings.calibration, st.settings.board,
                                       StudioOutput(st.settings.output)});
  } catch (const ti::studio::SourceError& e) {
    if (e.part() == ti::studio::SourcePart::kBoard)
      GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s", e.what()), (nullptr));
    else
      GST_ELEMENT_ERROR(self, RESOURCE, OPEN_READ, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  if (st.loaded.rig)
    GST_INFO_OBJECT(self, "using rig file %s", st.settings.rig.c_str());
  if (st.loaded.calibration)
    GST_INFO_OBJECT(self, "the caps carry the calibration of %s", st.settings.calibration.c_str());
  GST_INFO_OBJECT(self, "motion: %s", st.loaded.performance.description.c_str());
  Snapshot snap;
  snap.started = true;
  snap.output = st.settings.output;
  snap.cluster = st.settings.cluster;
  if (st.loaded.rig) {
    const ti::core::Camera& cam = st.loaded.rig->find(st.settings.cluster)->cameras[0];
    snap.fixed_width = cam.width;
    snap.fixed_height = cam.height;
  }
  snap.duration_s = st.loaded.performance.motion->duration_s().value_or(-1);
  snap.empty_frames = st.settings.empty_frames;
  gst_video_info_init(&st.video_info);
  arm_live_source(self, st, snap);
  self->impl->state = std::move(st);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->snapshot = snap;
  }
  return TRUE;
}

static gboolean ti_studio_src_stop(GstBaseSrc* src) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->snapshot = {};
  }
  self->impl->state.reset();
  return TRUE;
}

static GstCaps* ti_studio_src_get_caps(GstBaseSrc* src, GstCaps* filter) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  // Any thread: read the settings, or once started the running configuration, under the lock.
  GST_OBJECT_LOCK(self);
  const Snapshot snap = self->impl->snapshot;
  Settings s = self->impl->settings;
  GST_OBJECT_UNLOCK(self);
  if (snap.started) {
    s.output = snap.output;
    s.cluster = snap.cluster;
  }
  const int w = snap.started && snap.fixed_width > 0 ? snap.fixed_width : -1;
  const int h = snap.fixed_height;
  GstCaps* caps;
  if (s.output == TI_STUDIO_OUTPUT_COLOUR)
    caps = gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "RGB", nullptr);
  else
    caps = gst_caps_new_simple(media_type(s.output), "cluster", G_TYPE_INT, s.cluster, nullptr);
  GstStructure* st0 = gst_caps_get_structure(caps, 0);
  if (w > 0) {
    ti::gst::Fields(st0).set("width", gint(w)).set("height", gint(h));
  } else {
    gst_structure_set(st0, "width", GST_TYPE_INT_RANGE, 16, 4096, "height", GST_TYPE_INT_RANGE, 16,
                      4096, nullptr);
  }
  gst_structure_set(st0, "framerate", GST_TYPE_FRACTION_RANGE, 1, 1000, 1000, 1, nullptr);
  return ti::gst::filtered(caps, filter);
}

static GstCaps* ti_studio_src_fixate(GstBaseSrc* src, GstCaps* caps) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  caps = gst_caps_truncate(gst_caps_make_writable(caps));
  GstStructure* s = gst_caps_get_structure(caps, 0);
  gst_structure_fixate_field_nearest_int(s, "width", kDefaultWidth);
  gst_structure_fixate_field_nearest_int(s, "height", kDefaultHeight);
  gst_structure_fixate_field_nearest_fraction(s, "framerate", kDefaultFpsN, kDefaultFpsD);
  caps = GST_BASE_SRC_CLASS(ti_studio_src_parent_class)->fixate(src, caps);
  State* st = self->impl->state ? &*self->impl->state : nullptr;
  if (!st || st->settings.output == TI_STUDIO_OUTPUT_COLOUR)
    return caps;
  // The cluster types carry the calibration: add it for the rig at this size.
  int w = 0, h = 0, fn = 0, fd = 1;
  s = gst_caps_get_structure(caps, 0);
  gst_structure_get_int(s, "width", &w);
  gst_structure_get_int(s, "height", &h);
  gst_structure_get_fraction(s, "framerate", &fn, &fd);
  try {
    ti::core::Rig rig = st->loaded.calibration ? *st->loaded.calibration
                        : st->loaded.rig       ? *st->loaded.rig
                                         : ti::studio::make_studio_rig({.width = w, .height = h});
    const ti::core::Cluster* c = rig.find(st->settings.cluster);
    if (!c || c->cameras[0].width != w || c->cameras[0].height != h)
      return caps;  // set_caps reports it
    // The studio's room is the capture volume whichever calibration describes its cameras.
    const ti::core::Workspace workspace = rig.workspace.value_or(
        ti::core::Workspace{ti::studio::kWorkspaceMin, ti::studio::kWorkspaceMax});
    ti::gst::ClusterStreamInfo info{w, h, {fn, fd}, *c, workspace};
    gst_caps_unref(caps);
    return ti::gst::make_cluster_caps(media_type(st->settings.output), info);
  } catch (const std::exception& e) {
    GST_WARNING_OBJECT(self, "cannot build the calibration for %dx%d: %s", w, h, e.what());
    return caps;
  }
}

static gboolean ti_studio_src_negotiate(GstBaseSrc* src) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  if (GST_BASE_SRC_CLASS(ti_studio_src_parent_class)->negotiate(src))
    return TRUE;
  // Say why, when the rig file fixes the size and downstream wants another one.
  const State* st = self->impl->state ? &*self->impl->state : nullptr;
  if (st && st->loaded.rig && !st->studio) {
    const ti::core::Camera& cam = st->loaded.rig->find(st->settings.cluster)->cameras[0];
    g_autoptr(GstCaps) peer = gst_pad_peer_query_caps(GST_BASE_SRC_PAD(src), nullptr);
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("The rig file %s has %dx%d images, which downstream does not accept",
                       st->settings.rig.c_str(), cam.width, cam.height),
                      ("downstream accepts %" GST_PTR_FORMAT, peer));
  }
  return FALSE;
}

static gboolean ti_studio_src_set_caps(GstBaseSrc* src, GstCaps* caps) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  if (!self->impl->state)
    return FALSE;
  State& st = *self->impl->state;
  const GstStructure* s = gst_caps_get_structure(caps, 0);
  int w = 0, h = 0, fn = 0, fd = 1;
  if (!gst_structure_get_int(s, "width", &w) || !gst_structure_get_int(s, "height", &h) ||
      !gst_structure_get_fraction(s, "framerate", &fn, &fd) || fn <= 0 || fd <= 0) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Unusable caps (need a size and a frame rate > 0)"),
                      ("%" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  if (st.settings.output == TI_STUDIO_OUTPUT_COLOUR &&
      !gst_video_info_from_caps(&st.video_info, caps)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Unusable caps for the colour output"),
                      ("%" GST_PTR_FORMAT, caps));
    return FALSE;
  }
  // A new frame rate mid-stream: the next frame keeps the time it would have had.
  st.clock.set_rate(fn, fd);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->snapshot.fps_n = fn;
    self->impl->snapshot.fps_d = fd;
  }
  if (st.studio && st.width == w && st.height == h)
    return TRUE;
  try {
    build_studio(self, st, w, h);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("Cannot set up the studio: %s", e.what()),
                      (nullptr));
    return FALSE;
  }
  return TRUE;
}

// Live frames wait for their capture instant in create(), so the base class does not sync: its
// sync would also shift every timestamp by the first frame's lateness, a different shift in each
// source (GstBaseSrc's ts_offset), and one capture instant would arrive as several.
static void ti_studio_src_get_times(GstBaseSrc*, GstBuffer*, GstClockTime* start,
                                    GstClockTime* end) {
  *start = *end = GST_CLOCK_TIME_NONE;
}

// The pipeline's running time now; GST_CLOCK_TIME_NONE without a clock.
static GstClockTime running_time_now(TiStudioSrc* self) {
  GstClock* clock = gst_element_get_clock(GST_ELEMENT(self));
  if (!clock)
    return GST_CLOCK_TIME_NONE;
  const GstClockTime now = gst_clock_get_time(clock);
  gst_object_unref(clock);
  const GstClockTime base = gst_element_get_base_time(GST_ELEMENT(self));
  return now >= base ? now - base : 0;
}

// Live: waits until the clock reaches `instant` (running time), as a triggered camera exposes at
// its trigger. False when unlock() ended the wait (a flush or a stop).
static bool wait_for_instant(TiStudioSrc* self, GstClockTime instant) {
  GstClock* clock = gst_element_get_clock(GST_ELEMENT(self));
  if (!clock)
    return true;
  GstClockID id =
      gst_clock_new_single_shot_id(clock, gst_element_get_base_time(GST_ELEMENT(self)) + instant);
  gst_object_unref(clock);
  {
    const ti::gst::ObjectLock lock(self);
    if (self->impl->unlocked) {
      gst_clock_id_unref(id);
      return false;
    }
    self->impl->clock_id = id;
  }
  const GstClockReturn r = gst_clock_id_wait(id, nullptr);
  ti::gst::with_lock(self, [&] { self->impl->clock_id = nullptr; });
  gst_clock_id_unref(id);
  return r != GST_CLOCK_UNSCHEDULED;
}

static gboolean ti_studio_src_unlock(GstBaseSrc* src) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  const ti::gst::ObjectLock lock(self);
  self->impl->unlocked = true;
  if (self->impl->clock_id)
    gst_clock_id_unschedule(self->impl->clock_id);
  return TRUE;
}

static gboolean ti_studio_src_unlock_stop(GstBaseSrc* src) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  ti::gst::with_lock(self, [&] { self->impl->unlocked = false; });
  return TRUE;
}

static ti::studio::ClockSkew clock_skew(const Settings& s) {
  return {.ppm = s.clock_skew_ppm, .offset_ns = s.clock_offset_ns};
}

// Frames that the source's clock-offset puts before the running time 0 are not produced.
static void skip_frames_before_zero(State& st) {
  const ti::studio::ClockSkew skew = clock_skew(st.settings);
  while (!skew.of(st.clock.time_ns(st.clock.next_frame())))
    st.clock.advance();
}

// The running time of frame n: the frame clock's time through the source's clock skew (a frame
// before 0 is skipped first, by skip_frames_before_zero).
static GstClockTime frame_time(const State& st, guint64 n) {
  return clock_skew(st.settings).of(st.clock.time_ns(n)).value_or(0);
}

// Live: how far behind its capture instants a source may fall before it skips frames.
constexpr GstClockTime kLiveBacklog = 5 * GST_SECOND;

// Live: the frame to capture next, and the wait for its instant. Frame n is captured at n / rate
// of the pipeline's running time, the instant every live source shares, as triggered cameras
// do; a source that starts up slowly delivers its first frames late but at their instants, so
// that every source's frame n is the same instant. A source more than kLiveBacklog behind (it
// joined a running pipeline, or the machine stalled) skips to the instant that passed less than
// a frame ago instead of rendering the backlog. False when unlocked.
static bool next_live_frame(TiStudioSrc* self, State& st) {
  const GstClockTime instant = frame_time(st, st.clock.next_frame());
  const GstClockTime now = running_time_now(self);
  if (GST_CLOCK_TIME_IS_VALID(now) && now > instant + kLiveBacklog) {
    const GstClockTime period = frame_time(st, st.clock.next_frame() + 1) - instant;
    // The source's own clock's reading of a frame ago (the inverse of its skew).
    const ti::studio::ClockSkew skew = clock_skew(st.settings);
    const double own =
        (double(now) - double(period) - double(skew.offset_ns)) / (1.0 + skew.ppm / 1e6);
    st.clock.seek(own > 0 ? GstClockTime(own) : 0);
    skip_frames_before_zero(st);
    GST_DEBUG_OBJECT(self, "%s behind: frames skipped to %" GST_TIME_FORMAT,
                     ti::gst::clock_text(now - instant).c_str(),
                     GST_TIME_ARGS(frame_time(st, st.clock.next_frame())));
  }
  return wait_for_instant(self, frame_time(st, st.clock.next_frame()));
}

static GstFlowReturn ti_studio_src_create(GstPushSrc* src, GstBuffer** out) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  if (!self->impl->state || !self->impl->state->studio) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  State& st = *self->impl->state;
  skip_frames_before_zero(st);
  if (gst_base_src_is_live(GST_BASE_SRC(self)) && !next_live_frame(self, st))
    return GST_FLOW_FLUSHING;
  const guint64 n = st.clock.next_frame();
  const GstClockTime pts = frame_time(st, n);
  const GstClockTime next = frame_time(st, n + 1);
  // The first empty-frames frames show the empty studio; the performance starts after them.
  const ti::studio::SourceTime time = ti::studio::source_time(
      pts, ti::studio::frames_duration_ns(guint64(st.settings.empty_frames), st.clock.fps_n(),
                                          st.clock.fps_d()));
  if (const auto d = st.studio->duration_s(); d && time.performance_s > *d + 1e-9) {
    GST_INFO_OBJECT(self, "the motion ended at %.3f s", *d);
    return GST_FLOW_EOS;
  }
  // CPU time of this streaming thread: with twelve sources on two cores, wall time would
  // mostly measure waiting.
  const double c0 = ti::core::thread_cpu_ms();
  GstBuffer* buf = gst_buffer_new();
  try {
    const StudioOutput output = StudioOutput(st.settings.output);
    ti::studio::StudioFrame f =
        st.studio->render_output(output, time, pts, st.loaded.board ? &*st.loaded.board : nullptr);
    for (const cv::Mat* m : ti::studio::output_planes(f, output)) {
      // Raw video rows follow GStreamer's default strides (RGB rows padded to 4 bytes); the
      // project's own cluster types are tightly packed (docs/media-types.md).
      const gsize stride = st.settings.output == TI_STUDIO_OUTPUT_COLOUR
                               ? GST_VIDEO_INFO_PLANE_STRIDE(&st.video_info, 0)
                               : 0;
      const gsize row = m->cols * m->elemSize();
      GstMemory* mem =
          ti::gst::copy_plane_to_memory({m->data, ti::capture::plane_bytes(m->step, row, m->rows)},
                                        m->step, row, m->rows, stride);
      if (!mem)
        throw ti::core::Error("cannot map an output memory");
      gst_buffer_append_memory(buf, mem);
    }
    if (!time.empty && !st.loaded.board)
      ti::gst::add_pose_meta(buf,
                             ti::gst::studio_pose_sample(std::move(f), st.skeleton, st.triangles));
  } catch (const std::exception& e) {
    gst_buffer_unref(buf);
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED,
                      ("Cannot render frame %" G_GUINT64_FORMAT ": %s", n, e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  ti::gst::stamp_frame(buf, pts, next - pts, st.first);
  st.first = false;
  GST_BUFFER_OFFSET(buf) = n;
  GST_BUFFER_OFFSET_END(buf) = n + 1;
  st.clock.advance();
  const double ms = ti::core::thread_cpu_ms() - c0;
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.frames++;
    self->impl->stats.render_ms_total += ms;
  }
  GST_LOG_OBJECT(self, "frame %" G_GUINT64_FORMAT " at %.3f s rendered in %.2f ms", n, time.t_s,
                 ms);
  *out = buf;
  return GST_FLOW_OK;
}

static gboolean ti_studio_src_is_seekable(GstBaseSrc*) {
  return TRUE;
}

static gboolean ti_studio_src_do_seek(GstBaseSrc* src, GstSegment* segment) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  if (!self->impl->state)
    return FALSE;
  if (segment->rate < 0) {
    GST_WARNING_OBJECT(self, "reverse playback is not supported");
    return FALSE;
  }
  State& st = *self->impl->state;
  // Continue from the segment's position: the new start after a seek that sets one, the
  // current position after a seek that only changes the stop.
  segment->time = segment->start;
  const GstClockTime from = segment->position;
  // First frame whose timestamp is at or after `from` (counted once the frame rate is known
  // when the seek comes before negotiation).
  st.clock.seek(from);
  st.first = true;
  return TRUE;
}

static gboolean ti_studio_src_query(GstBaseSrc* src, GstQuery* query) {
  TiStudioSrc* self = TI_STUDIO_SRC(src);
  // Any thread: answer from the snapshot.
  const Snapshot snap = ti::gst::locked_copy(self, self->impl->snapshot);
  switch (GST_QUERY_TYPE(query)) {
    case GST_QUERY_LATENCY:
      if (snap.fps_n > 0) {
        const GstClockTime frame = gst_util_uint64_scale(GST_SECOND, snap.fps_d, snap.fps_n);
        gst_query_set_latency(query, gst_base_src_is_live(src), frame, frame);
        return TRUE;
      }
      break;
    case GST_QUERY_DURATION: {
      GstFormat format;
      gst_query_parse_duration(query, &format, nullptr);
      if (format == GST_FORMAT_TIME && snap.started) {
        // A BVH motion ends; the procedural form does not (-1).
        const GstClockTime empty_ns =
            ti::studio::frames_duration_ns(guint64(snap.empty_frames), snap.fps_n, snap.fps_d);
        gst_query_set_duration(
            query, GST_FORMAT_TIME,
            snap.duration_s >= 0
                ? GstClockTime(std::llround(snap.duration_s * GST_SECOND)) + empty_ns
                : GST_CLOCK_TIME_NONE);
        return TRUE;
      }
      break;
    }
    default:
      break;
  }
  return GST_BASE_SRC_CLASS(ti_studio_src_parent_class)->query(src, query);
}

static void ti_studio_src_set_property(GObject* object, guint id, const GValue* value,
                                       GParamSpec* pspec) {
  ti::plugin::set_table_property<TiStudioSrc, properties>(object, id, value, pspec);
  // GstBaseSrc decides about prerolling before start(): tell it now (it takes the lock itself).
  if (id == prop_is_live)
    gst_base_src_set_live(GST_BASE_SRC(object), g_value_get_boolean(value));
}

static void ti_studio_src_class_init(TiStudioSrcClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseSrcClass* base_class = GST_BASE_SRC_CLASS(klass);
  GstPushSrcClass* push_class = GST_PUSH_SRC_CLASS(klass);
  gobject_class->set_property = ti_studio_src_set_property;
  gobject_class->get_property = ti::plugin::get_table_property<TiStudioSrc, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiStudioSrc, &ti_studio_src_parent_class>;
  base_class->start = ti_studio_src_start;
  base_class->stop = ti_studio_src_stop;
  base_class->get_caps = ti_studio_src_get_caps;
  base_class->fixate = ti_studio_src_fixate;
  base_class->set_caps = ti_studio_src_set_caps;
  base_class->negotiate = ti_studio_src_negotiate;
  base_class->get_times = ti_studio_src_get_times;
  base_class->unlock = ti_studio_src_unlock;
  base_class->unlock_stop = ti_studio_src_unlock_stop;
  base_class->is_seekable = ti_studio_src_is_seekable;
  base_class->do_seek = ti_studio_src_do_seek;
  base_class->query = ti_studio_src_query;
  push_class->create = ti_studio_src_create;

  prop_is_live = ti::plugin::studio_src::install_properties(properties, gobject_class);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last start: frames rendered and mean-render-ms, the mean CPU "
                         "time to render one frame",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-studio-stats")
                                      .set("frames", guint64(st.frames))
                                      .set("mean-render-ms",
                                           double(st.frames ? st.render_ms_total / st.frames : 0.0))
                                      .take());
      });

  static const char* kSrcCaps =
      "video/x-ti-cluster, width=(int)[16, 4096], height=(int)[16, 4096], "
      "framerate=(fraction)[1/1000, 1000/1], cluster=(int)[0, 255]; "
      "video/x-ti-rgbd, width=(int)[16, 4096], height=(int)[16, 4096], "
      "framerate=(fraction)[1/1000, 1000/1], cluster=(int)[0, 255]; "
      "video/x-raw, format=(string)RGB, width=(int)[16, 4096], height=(int)[16, 4096], "
      "framerate=(fraction)[1/1000, 1000/1]";
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS, kSrcCaps);
  ti::plugin::set_metadata(
      element_class, "Synthetic tele-immersion studio", "Source/Video",
      "Renders one camera cluster's view of a moving, textured performer, with ground truth");
  GST_DEBUG_CATEGORY_INIT(ti_studio_src_debug, "tistudiosrc", 0, "Synthetic studio source");
}

static void ti_studio_src_init(TiStudioSrc* self) {
  self->impl = new Impl();
  gst_base_src_set_format(GST_BASE_SRC(self), GST_FORMAT_TIME);
  gst_base_src_set_live(GST_BASE_SRC(self), kDefaultIsLive);
}
