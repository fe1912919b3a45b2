/**
 * SECTION:element-ticlustermux
 * @title: ticlustermux
 *
 * Assembles one camera cluster's stream from four raw video streams, matched by time.
 *
 * The inputs are the reference, second and third monochrome cameras (`sink_ref`, `sink_second`,
 * `sink_third`, `video/x-raw,format=GRAY8`) and the colour camera (`sink_colour`,
 * `video/x-raw,format=RGB`). The output is `video/x-ti-cluster` (docs/media-types.md): one buffer
 * per reference frame holding four tightly packed memories (reference, second, third, colour),
 * with the calibration of cluster #ticlustermux:cluster of the rig file #ticlustermux:rig in the
 * caps. Every input must have the size its camera is calibrated for in the rig; the frame rate is
 * the reference input's.
 *
 * Matching: for every reference frame, each other camera contributes the frame whose running
 * time (in that input's segment) is nearest to the reference frame's, if it lies within
 * #ticlustermux:tolerance; older frames are dropped. When a camera has no frame within the
 * tolerance, the reference frame is dropped (not output) and counted in #ticlustermux:stats;
 * the first drop posts a warning. An output buffer has the reference frame's PTS and duration.
 *
 * Live pipelines: the element waits for a late camera until the reference frame's running time
 * plus the upstream latency, the tolerance and #GstAggregator:latency; then it drops the frame,
 * so a stalled camera never stalls the cluster. Without live sources it waits for every input,
 * and drops nothing when the inputs are complete. The stream ends when the reference input does.
 *
 * ## Example launch lines
 *
 * Four V4L2 cameras as cluster 0 of rig.yaml, its colour camera on screen:
 * |[
 * gst-launch-1.0 ticlustermux name=m rig=rig.yaml cluster=0 ! ticlusterdemux name=d \
 *   d.src_colour ! queue ! videoconvert ! autovideosink \
 *   v4l2src device=/dev/video0 ! videoconvert ! videoscale ! \
 *     video/x-raw,format=GRAY8 ! m.sink_ref \
 *   v4l2src device=/dev/video1 ! videoconvert ! videoscale ! \
 *     video/x-raw,format=GRAY8 ! m.sink_second \
 *   v4l2src device=/dev/video2 ! videoconvert ! videoscale ! \
 *     video/x-raw,format=GRAY8 ! m.sink_third \
 *   v4l2src device=/dev/video3 ! videoconvert ! videoscale ! \
 *     video/x-raw,format=RGB ! m.sink_colour
 * ]|
 *
 * The studio's cluster 0 taken apart and put together again:
 * |[
 * gst-launch-1.0 tistudiosrc rig=rig.yaml num-buffers=30 ! ticlusterdemux name=d \
 *   ticlustermux name=m rig=rig.yaml ! fakesink \
 *   d.src_ref ! queue ! m.sink_ref  d.src_second ! queue ! m.sink_second \
 *   d.src_third ! queue ! m.sink_third  d.src_colour ! queue ! m.sink_colour
 * ]|
 *
 * See also: #ticlusterdemux, #tidragonflysrc, #titrinocular
 */
#include <gst/base/gstaggregator.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <array>
#include <atomic>
#include <exception>
#include <optional>
#include <string>

#include "capture/cluster_stream.h"
#include "core/error.h"
#include "core/rig.h"
#include "element_class.h"
#include "elements.h"
#include "gst/aggregator_time.h"
#include "gst/caps.h"
#include "gst/cluster_roles.h"
#include "gst/input_matching.h"
#include "gst/media_types.h"
#include "gst/meta_copy.h"
#include "gst/object_lock.h"
#include "gst/pad_template.h"
#include "gst/plane_memory.h"
#include "gst/structure_builder.h"
#include "gst/timing.h"
#include "io/rig_file.h"
#include "param_flags.h"
#include "property_table.h"
#include "rig_properties.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_mux_debug);
#define GST_CAT_DEFAULT ti_cluster_mux_debug

#define TI_TYPE_CLUSTER_MUX (ti_cluster_mux_get_type())
G_DECLARE_FINAL_TYPE(TiClusterMux, ti_cluster_mux, TI, CLUSTER_MUX, GstAggregator)

namespace {

using ti::gst::BufferPtr;
using ti::gst::Chosen;
using ti::gst::clock_text;
using ti::gst::frame_period;

using ti::gst::kPadSuffix;
using ti::gst::kRoles;
using ti::gst::raw_format;
using ti::gst::raw_format_name;
using ti::gst::role_text;

constexpr int kRef = static_cast<int>(ti::core::CameraRole::kReference);
constexpr int kDefaultCluster = 0;
constexpr guint64 kDefaultTolerance = 10 * GST_MSECOND;
// Until the reference input's frame rate is known, a live timeout without a reference frame
// moves the deadline on by this much.
constexpr GstClockTime kFallbackPeriod = 100 * GST_MSECOND;

struct Settings {
  std::string rig;
  int cluster = kDefaultCluster;
  guint64 tolerance = kDefaultTolerance;  // 0: half a frame of the reference input
};

struct Stats {
  guint64 frames_out = 0;
  ti::gst::MissingFrames dropped;  // reference frames not output; the first posts a warning
  std::array<guint64, kRoles> missing{};
};

struct PadState {
  GstVideoInfo info;
  bool has_info = false;
  ti::gst::SlottedInput input;  // the input's queue and its one-frame slot
};

using Choices = std::array<ti::gst::InputChoice, kRoles>;  // each input's frame for one output

// Running state, from start() to stop(). Touched by the aggregator's thread, and by start(),
// stop() and flush(), which run while that thread is stopped.
struct State {
  Settings settings;
  ti::core::Cluster cluster;                     // calibration only (no GUIDs or trigger)
  std::optional<ti::core::Workspace> workspace;  // the rig's, for the caps
  int width = 0, height = 0;
  std::array<PadState, kRoles> pads;
  GstClockTime tolerance = kDefaultTolerance;
  int fps_n = 0, fps_d = 1;  // of the reference input
  bool negotiated = false;
  bool seen_reference = false;
  bool discont = true;
  ti::gst::OutputSegment output_segment;  // the reference input's
};

// What the inputs' streaming threads need (caps checks and queries), set by start().
struct Snapshot {
  bool started = false;
  std::string rig;
  int cluster = 0;
  std::array<int, kRoles> widths{}, heights{};
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  Snapshot snapshot;  // guarded by the object lock
  std::optional<State> state;
  std::array<GstAggregatorPad*, kRoles> pads{};  // owned by the element
  // Set by a FLUSH_STOP on one input; the aggregator's thread then drops what it holds of it.
  std::array<std::atomic<bool>, kRoles> flushed{};
};

ti::plugin::PropertyTable<Impl> properties;

std::string pad_name(int role) {
  return std::string("sink_") + kPadSuffix[role];
}

}  // namespace

struct _TiClusterMux {
  GstAggregator parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiClusterMux, ti_cluster_mux, GST_TYPE_AGGREGATOR)
GST_ELEMENT_REGISTER_DEFINE(ticlustermux, "ticlustermux", GST_RANK_NONE, TI_TYPE_CLUSTER_MUX)

static int role_of(TiClusterMux* self, GstAggregatorPad* pad) {
  for (int r = 0; r < kRoles; ++r)
    if (self->impl->pads[r] == pad)
      return r;
  return -1;
}

static gboolean ti_cluster_mux_start(GstAggregator* agg) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  State st;
  {
    const ti::gst::ObjectLock lock(self);
    st.settings = self->impl->settings;
    self->impl->stats = {};
  }
  if (st.settings.rig.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND,
                      ("No rig file: set the rig property to the cluster's rig file (YAML)"),
                      (nullptr));
    return FALSE;
  }
  ti::core::Rig rig;
  try {
    rig = ti::io::load_rig(st.settings.rig);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, OPEN_READ, ("Cannot use the rig file: %s", e.what()),
                      (nullptr));
    return FALSE;
  }
  try {
    st.cluster = ti::capture::stream_cluster(rig, st.settings.cluster, st.settings.rig);
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  st.workspace = rig.workspace;
  const ti::core::Camera& ref = st.cluster.camera(ti::core::CameraRole::kReference);
  st.width = ref.width;
  st.height = ref.height;
  st.tolerance = st.settings.tolerance > 0 ? st.settings.tolerance : kDefaultTolerance;
  for (int r = 0; r < kRoles; ++r) {
    gst_video_info_init(&st.pads[r].info);
    st.pads[r].input = ti::gst::SlottedInput(self->impl->pads[r], "matched");
  }
  Snapshot snap;
  snap.started = true;
  snap.rig = st.settings.rig;
  snap.cluster = st.cluster.id;
  for (int r = 0; r < kRoles; ++r) {
    snap.widths[r] = st.cluster.cameras[r].width;
    snap.heights[r] = st.cluster.cameras[r].height;
  }
  const GstClockTime tolerance = st.tolerance;
  self->impl->state = std::move(st);
  for (auto& f : self->impl->flushed)
    f = false;
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->snapshot = snap;
  }
  // A frame may come up to the tolerance after its reference frame: that is latency.
  gst_aggregator_set_latency(agg, tolerance, tolerance);
  GST_INFO_OBJECT(self, "cluster %d of %s, %dx%d", snap.cluster, snap.rig.c_str(), snap.widths[0],
                  snap.heights[0]);
  return TRUE;
}

static gboolean ti_cluster_mux_stop(GstAggregator* agg) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->snapshot = {};
  }
  self->impl->state.reset();
  return TRUE;
}

static GstFlowReturn ti_cluster_mux_flush(GstAggregator* agg) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  if (State* st = self->impl->state ? &*self->impl->state : nullptr) {
    for (PadState& p : st->pads)
      p.input.clear();
    st->output_segment.reset();
    st->discont = true;
  }
  for (auto& f : self->impl->flushed)
    f = false;
  return GST_FLOW_OK;
}

// "" when `caps` suit input `role`; else what is wrong (any thread).
static std::string check_input_caps(TiClusterMux* self, int role, GstCaps* caps) {
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, caps) || GST_VIDEO_INFO_FORMAT(&info) != raw_format(role))
    return pad_name(role) + ": expected video/x-raw,format=" + raw_format_name(role);
  const Snapshot snap = ti::gst::locked_copy(self, self->impl->snapshot);
  if (!snap.started)
    return pad_name(role) + ": caps before the element started";
  const int w = GST_VIDEO_INFO_WIDTH(&info), h = GST_VIDEO_INFO_HEIGHT(&info);
  if (w != snap.widths[role] || h != snap.heights[role])
    return pad_name(role) + ": " + std::to_string(w) + "x" + std::to_string(h) + " but cluster " +
           std::to_string(snap.cluster) + "'s " + role_text(role) + " camera is calibrated for " +
           std::to_string(snap.widths[role]) + "x" + std::to_string(snap.heights[role]) +
           " (rig file " + snap.rig + ")";
  return "";
}

static GstFlowReturn ti_cluster_mux_sink_event_pre_queue(GstAggregator* agg, GstAggregatorPad* pad,
                                                         GstEvent* event) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  const int role = role_of(self, pad);
  if (role >= 0 && GST_EVENT_TYPE(event) == GST_EVENT_CAPS) {
    GstCaps* caps = nullptr;
    gst_event_parse_caps(event, &caps);
    const std::string problem = check_input_caps(self, role, caps);
    if (!problem.empty()) {
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s", problem.c_str()),
                        ("refused caps %" GST_PTR_FORMAT, caps));
      gst_event_unref(event);
      return GST_FLOW_NOT_NEGOTIATED;
    }
  }
  if (role >= 0 && GST_EVENT_TYPE(event) == GST_EVENT_FLUSH_STOP)
    self->impl->flushed[role] = true;
  return GST_AGGREGATOR_CLASS(ti_cluster_mux_parent_class)->sink_event_pre_queue(agg, pad, event);
}

// Serialized events, on the aggregator's thread.
static gboolean ti_cluster_mux_sink_event(GstAggregator* agg, GstAggregatorPad* pad,
                                          GstEvent* event) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  const int role = role_of(self, pad);
  State* st = self->impl->state ? &*self->impl->state : nullptr;
  const GstEventType type = GST_EVENT_TYPE(event);
  if (st && role >= 0 && type == GST_EVENT_CAPS) {
    GstCaps* caps = nullptr;
    gst_event_parse_caps(event, &caps);
    PadState& p = st->pads[role];
    p.has_info = gst_video_info_from_caps(&p.info, caps);
    p.input.set_frame_period(
        p.has_info ? frame_period(GST_VIDEO_INFO_FPS_N(&p.info), GST_VIDEO_INFO_FPS_D(&p.info))
                   : GST_CLOCK_TIME_NONE);
    if (role == kRef && p.has_info) {
      st->fps_n = GST_VIDEO_INFO_FPS_N(&p.info);
      st->fps_d = GST_VIDEO_INFO_FPS_D(&p.info);
      const GstClockTime period = frame_period(st->fps_n, st->fps_d);
      if (st->settings.tolerance == 0) {
        st->tolerance = GST_CLOCK_TIME_IS_VALID(period) ? period / 2 : kDefaultTolerance;
        gst_aggregator_set_latency(agg, st->tolerance, st->tolerance);
      }
      GST_DEBUG_OBJECT(self, "reference at %d/%d, tolerance %" GST_TIME_FORMAT, st->fps_n,
                       st->fps_d, GST_TIME_ARGS(st->tolerance));
      gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg));
    }
  }
  const gboolean ret =
      GST_AGGREGATOR_CLASS(ti_cluster_mux_parent_class)->sink_event(agg, pad, event);
  if (st && role == kRef && type == GST_EVENT_SEGMENT && !st->pads[kRef].input.holds_frame()) {
    const GstSegment segment = ti::gst::pad_segment(pad);
    if (segment.format == GST_FORMAT_TIME)
      st->output_segment.follow(agg, segment);
  }
  return ret;
}

static gboolean ti_cluster_mux_sink_query(GstAggregator* agg, GstAggregatorPad* pad,
                                          GstQuery* query) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  const int role = role_of(self, pad);
  if (role >= 0 && GST_QUERY_TYPE(query) == GST_QUERY_CAPS) {
    // The rig's size first, so that an upstream videoscale picks it; any size after it, so that
    // a wrong size reaches the caps event and its clear error.
    GstCaps* filter = nullptr;
    gst_query_parse_caps(query, &filter);
    GstCaps* caps = gst_pad_get_pad_template_caps(GST_PAD(pad));
    const Snapshot snap = ti::gst::locked_copy(self, self->impl->snapshot);
    if (snap.started)
      caps = ti::gst::prefer_size(caps, snap.widths[role], snap.heights[role]);
    caps = ti::gst::filtered(caps, filter);
    gst_query_set_caps_result(query, caps);
    gst_caps_unref(caps);
    return TRUE;
  }
  return GST_AGGREGATOR_CLASS(ti_cluster_mux_parent_class)->sink_query(agg, pad, query);
}

static gboolean ti_cluster_mux_propose_allocation(GstAggregator*, GstAggregatorPad*, GstQuery*,
                                                  GstQuery* query) {
  // Frames are read through GstVideoFrame, which honours a GstVideoMeta's strides.
  gst_query_add_allocation_meta(query, GST_VIDEO_META_API_TYPE, nullptr);
  return TRUE;
}

static GstFlowReturn ti_cluster_mux_update_src_caps(GstAggregator* agg, GstCaps* downstream,
                                                    GstCaps** ret) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  *ret = nullptr;
  State* st = self->impl->state ? &*self->impl->state : nullptr;
  if (!st || !st->pads[kRef].has_info)
    return GST_AGGREGATOR_FLOW_NEED_DATA;  // the frame rate comes with the reference's caps
  GstCaps* caps = nullptr;
  try {
    const ti::gst::ClusterStreamInfo info{
        st->width, st->height, {st->fps_n, st->fps_d}, st->cluster, st->workspace};
    caps = ti::gst::make_cluster_caps(ti::gst::kClusterMediaType, info);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("Cannot describe cluster %d: %s", st->cluster.id, e.what()), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  return ti::gst::offer_src_caps(agg, caps, downstream, ret,
                                 "cluster " + std::to_string(st->cluster.id) + "'s stream (" +
                                     std::to_string(st->width) + "x" + std::to_string(st->height) +
                                     " at " + std::to_string(st->fps_n) + "/" +
                                     std::to_string(st->fps_d) + ")");
}

static gboolean ti_cluster_mux_negotiated_src_caps(GstAggregator* agg, GstCaps* caps) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  GST_DEBUG_OBJECT(self, "output caps %" GST_PTR_FORMAT, caps);
  if (self->impl->state)
    self->impl->state->negotiated = true;
  return TRUE;
}

// The frame of input `role` in one tightly packed memory (shared when its rows are tight).
static GstMemory* packed_memory(const State& st, int role, GstBuffer* buffer) {
  const PadState& p = st.pads[role];
  if (!p.has_info)
    throw ti::core::Error(pad_name(role) + ": a frame before the caps");
  GstMemory* mem = nullptr;
  try {
    mem = ti::gst::packed_plane_memory(p.info, buffer);
  } catch (const ti::core::Error& e) {
    throw ti::core::Error(pad_name(role) + ": " + e.what());
  }
  if (!mem)
    throw ti::core::Error("cannot allocate an output memory");
  return mem;
}

// No reference frame: the end of the stream, more data needed, or (live, and none by the
// deadline) the deadline moved on by a frame.
static GstFlowReturn without_reference(TiClusterMux* self, State& st, bool timeout) {
  GstAggregator* agg = GST_AGGREGATOR(self);
  if (gst_aggregator_pad_is_eos(st.pads[kRef].input.pad())) {
    GST_INFO_OBJECT(self, "the reference input ended");
    return GST_FLOW_EOS;
  }
  if (!timeout)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  // Live, and no reference frame by the deadline: move the deadline on by a frame.
  const GstClockTime period = ti::gst::period_or(st.fps_n, st.fps_d, kFallbackPeriod);
  const GstClockTime position = ti::gst::output_position(agg);
  if (st.seen_reference)
    ti::gst::with_lock(self, [&] { self->impl->stats.missing[kRef]++; });
  GST_DEBUG_OBJECT(self, "timeout without a reference frame at %" GST_TIME_FORMAT,
                   GST_TIME_ARGS(position));
  ti::gst::advance_output_position(GST_AGGREGATOR(self), position + period);
  return GST_FLOW_OK;
}

// Live: the deadline that passed was for an earlier frame, which the reference camera skipped:
// this frame gets its own deadline before its cameras are given up.
static GstFlowReturn own_deadline(TiClusterMux* self, State& st,
                                  const ti::gst::TimedFrame& reference) {
  ti::gst::with_lock(self, [&] { self->impl->stats.missing[kRef]++; });
  st.output_segment.follow(GST_AGGREGATOR(self), reference.segment);
  ti::gst::advance_output_position(GST_AGGREGATOR(self), GST_BUFFER_PTS(reference.buffer.get()));
  return GST_FLOW_OK;
}

// The other cameras' frames matched to the reference frame at `ref_time`; true when one of them
// waits for more data (the queues then freed of what is decided).
static bool match_cameras(TiClusterMux* self, State& st, GstClockTime ref_time, bool timeout,
                          Choices& choice) {
  bool wait = false;
  for (int r = 0; r < kRoles; ++r) {
    if (r == kRef)
      continue;
    const bool more = !timeout && !gst_aggregator_pad_is_eos(self->impl->pads[r]);
    choice[r] = st.pads[r].input.match(ref_time, st.tolerance, more);
    wait = wait || choice[r].wait;
  }
  if (wait) {
    // Free the queues of what is decided, so that upstream can push the frames still needed.
    for (int r = 0; r < kRoles; ++r)
      st.pads[r].input.park(choice[r]);
  }
  return wait;
}

// The output buffer of a complete frame: every camera's frame, the reference frame's metas, PTS
// and duration; the frames are used up.
static GstBuffer* pack_frame(State& st, const Choices& choice, GstBuffer* ref_buffer,
                             GstClockTime pts, GstClockTime duration) {
  auto chosen = [&](int r) { return st.pads[r].input.frame(choice[r]).buffer.get(); };
  GstBuffer* out = gst_buffer_new();
  try {
    for (int r = 0; r < kRoles; ++r)
      gst_buffer_append_memory(out, packed_memory(st, r, chosen(r)));
  } catch (...) {
    gst_buffer_unref(out);
    throw;
  }
  ti::gst::copy_tagless_metas(ref_buffer, out);
  ti::gst::stamp_frame(out, pts, duration,
                       st.discont || GST_BUFFER_FLAG_IS_SET(ref_buffer, GST_BUFFER_FLAG_DISCONT));
  st.discont = false;
  for (int r = 0; r < kRoles; ++r)
    st.pads[r].input.consume(choice[r]);
  return out;
}

// An incomplete frame: dropped and counted per missing camera; the first drop warns.
static void drop_frame(TiClusterMux* self, State& st, const Choices& choice, GstClockTime pts) {
  std::string missing;
  bool first = false;
  {
    const ti::gst::ObjectLock lock(self);
    first = self->impl->stats.dropped.count();
    for (int r = 0; r < kRoles; ++r)
      if (choice[r].where == Chosen::kNone) {
        self->impl->stats.missing[r]++;
        missing += (missing.empty() ? "" : ", ") + role_text(r);
      }
  }
  // The reference frame and what matched it are used up.
  for (int r = 0; r < kRoles; ++r)
    st.pads[r].input.consume(choice[r]);
  st.discont = true;
  GST_DEBUG_OBJECT(self, "dropping the frame at %" GST_TIME_FORMAT " (no %s frame)",
                   GST_TIME_ARGS(pts), missing.c_str());
  if (first) {
    const std::string tolerance = clock_text(st.tolerance);
    const std::string at = clock_text(pts);
    GST_ELEMENT_WARNING(self, STREAM, FAILED,
                        ("Dropping cluster frames: no frame from the %s camera within %s of the "
                         "reference frame at %s",
                         missing.c_str(), tolerance.c_str(), at.c_str()),
                        ("frames are dropped whenever a camera misses one; the stats property "
                         "counts them"));
  }
}

// One reference frame: output with a frame of every camera matched to it, or dropped; each
// input's frames are chosen by its SlottedInput (lib/gst/input_matching.h).
static GstFlowReturn aggregate_frames(TiClusterMux* self, bool timeout) {
  GstAggregator* agg = GST_AGGREGATOR(self);
  if (!self->impl->state)
    return GST_FLOW_FLUSHING;
  State& st = *self->impl->state;
  for (int r = 0; r < kRoles; ++r)
    if (self->impl->flushed[r].exchange(false))
      st.pads[r].input.clear();

  // The reference frame.
  Choices choice;
  ti::gst::SlottedInput& ref = st.pads[kRef].input;
  if ((choice[kRef] = ref.first()).where == Chosen::kNone)
    return without_reference(self, st, timeout);
  st.seen_reference = true;
  const ti::gst::TimedFrame& reference = ref.frame(choice[kRef]);
  const GstClockTime ref_time = reference.running_time;
  if (timeout && ref_time > gst_aggregator_simple_get_next_time(agg))
    return own_deadline(self, st, reference);

  // The other cameras.
  if (match_cameras(self, st, ref_time, timeout, choice))
    return GST_AGGREGATOR_FLOW_NEED_DATA;

  BufferPtr ref_buffer(gst_buffer_ref(reference.buffer.get()));
  const GstSegment ref_segment = reference.segment;
  const GstClockTime pts = GST_BUFFER_PTS(ref_buffer.get());
  GstClockTime duration = GST_BUFFER_DURATION(ref_buffer.get());
  if (!GST_CLOCK_TIME_IS_VALID(duration))
    duration = frame_period(st.fps_n, st.fps_d);
  st.output_segment.follow(agg, ref_segment);

  bool complete = true;
  for (int r = 0; r < kRoles; ++r)
    complete = complete && choice[r].where != Chosen::kNone;
  GstFlowReturn ret = GST_FLOW_OK;
  if (complete) {
    GstBuffer* out = pack_frame(st, choice, ref_buffer.get(), pts, duration);
    if (!st.negotiated && !gst_aggregator_negotiate(agg)) {
      gst_buffer_unref(out);
      return GST_FLOW_NOT_NEGOTIATED;
    }
    gst_aggregator_selected_samples(agg, pts, GST_CLOCK_TIME_NONE, duration, nullptr);
    ti::gst::with_lock(self, [&] { self->impl->stats.frames_out++; });
    GST_LOG_OBJECT(self, "frame at %" GST_TIME_FORMAT, GST_TIME_ARGS(pts));
    ret = gst_aggregator_finish_buffer(agg, out);
  } else {
    drop_frame(self, st, choice, pts);
  }
  ti::gst::advance_output_position(GST_AGGREGATOR(self),
                                   GST_CLOCK_TIME_IS_VALID(duration) ? pts + duration : pts);
  return ret;
}

static GstFlowReturn ti_cluster_mux_aggregate(GstAggregator* agg, gboolean timeout) {
  TiClusterMux* self = TI_CLUSTER_MUX(agg);
  try {
    return aggregate_frames(self, timeout);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot assemble the cluster frame: %s", e.what()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
}

static void ti_cluster_mux_class_init(TiClusterMuxClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstAggregatorClass* agg_class = GST_AGGREGATOR_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiClusterMux, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiClusterMux, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiClusterMux, &ti_cluster_mux_parent_class>;
  agg_class->start = ti_cluster_mux_start;
  agg_class->stop = ti_cluster_mux_stop;
  agg_class->flush = ti_cluster_mux_flush;
  agg_class->sink_event_pre_queue = ti_cluster_mux_sink_event_pre_queue;
  agg_class->sink_event = ti_cluster_mux_sink_event;
  agg_class->sink_query = ti_cluster_mux_sink_query;
  agg_class->propose_allocation = ti_cluster_mux_propose_allocation;
  agg_class->update_src_caps = ti_cluster_mux_update_src_caps;
  agg_class->negotiated_src_caps = ti_cluster_mux_negotiated_src_caps;
  agg_class->aggregate = ti_cluster_mux_aggregate;
  agg_class->get_next_time = gst_aggregator_simple_get_next_time;

  const auto ready_only = ti::plugin::kReadyOnly;
  ti::plugin::install_rig_properties(
      properties, gobject_class,
      "Rig file (YAML, docs/rig-file.md) with the cluster's calibration; read "
      "when the element starts",
      &Settings::rig, &Settings::cluster, kDefaultCluster);
  properties.add(
      gobject_class,
      g_param_spec_uint64("tolerance", "Tolerance",
                          "Largest difference in running time (ns) between a reference frame and "
                          "the frames matched with it; 0 = half a frame of the reference input. "
                          "Added to the latency; at most 10 s",
                          0, 10 * GST_SECOND, kDefaultTolerance, ready_only),
      &Settings::tolerance);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last start: frames-out, frames-dropped (reference frames not "
                         "output), and per camera missing-reference (live timeouts without a "
                         "reference frame), missing-second, missing-third, missing-colour "
                         "(reference frames without a frame of that camera)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        GstStructure* stats = ti::gst::StructureBuilder("application/x-ti-cluster-mux-stats")
                                  .set("frames-out", guint64(st.frames_out))
                                  .set("frames-dropped", guint64(st.dropped.frames))
                                  .take();
        for (int r = 0; r < kRoles; ++r) {
          const std::string field = "missing-" + role_text(r);
          ti::gst::Fields(stats).set(field, guint64(st.missing[r]));
        }
        g_value_take_boxed(value, stats);
      });

  for (int r = 0; r < kRoles; ++r) {
    g_autofree char* caps = g_strdup_printf(
        "video/x-raw, format=(string)%s, width=(int)[1, 65535], height=(int)[1, 65535], "
        "framerate=(fraction)[0/1, 2147483647/1]",
        raw_format_name(r));
    ti::gst::add_pad_template(element_class, pad_name(r).c_str(), GST_PAD_SINK, GST_PAD_ALWAYS,
                              caps, GST_TYPE_AGGREGATOR_PAD);
  }
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            ti::gst::kClusterTemplateCaps, GST_TYPE_AGGREGATOR_PAD);
  ti::plugin::set_metadata(
      element_class, "Camera cluster muxer", "Codec/Muxer/Video",
      "Assembles the three monochrome and the colour camera of a cluster into one "
      "video/x-ti-cluster stream, matching frames by time, with the rig's calibration in the caps");
  GST_DEBUG_CATEGORY_INIT(ti_cluster_mux_debug, "ticlustermux", 0, "Camera cluster muxer");
}

static void ti_cluster_mux_init(TiClusterMux* self) {
  self->impl = new Impl();
  GstElementClass* klass = GST_ELEMENT_GET_CLASS(self);
  for (int r = 0; r < kRoles; ++r) {
    const std::string name = pad_name(r);
    GstPadTemplate* templ = gst_element_class_get_pad_template(klass, name.c_str());
    auto* pad =
        GST_AGGREGATOR_PAD(g_object_new(GST_TYPE_AGGREGATOR_PAD, "name", name.c_str(), "direction",
                                        GST_PAD_SINK, "template", templ, nullptr));
    self->impl->pads[r] = pad;
    gst_element_add_pad(GST_ELEMENT(self), GST_PAD(pad));
  }
}
