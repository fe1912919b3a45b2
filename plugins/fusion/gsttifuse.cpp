/**
 * SECTION:element-tifuse
 * @title: tifuse
 *
 * Fuses the depth and colour maps of camera clusters into one coloured point cloud per frame.
 *
 * The inputs are `video/x-ti-rgbd`, one cluster per request pad `sink_%u`, calibration in the
 * caps; the output is `application/x-ti-cloud` with the cluster index of every point
 * (docs/media-types.md), as the fusion machine of the original tele-immersion system made it:
 * every pixel with depth is back-projected with its cluster's calibration, points outside
 * #tifuse:crop-box (by default the workspace of the inputs' rig file, which their caps carry) are
 * dropped, points of overlapping clusters are merged on a voxel grid of
 * #tifuse:voxel-size, and optionally statistical outliers are removed (docs/fusion.md). The
 * output caps carry the inputs' reference cameras as `views`, for the skeleton tracker's
 * free-space term.
 *
 * Frames: the clusters of a triggered rig capture at shared instants, one frame period apart,
 * and a fused frame is one capture instant with every cluster's frame that lies within
 * #tifuse:tolerance of it (running time); its PTS is the instant. The instants are followed from
 * the frames: the first is the median of the first frames, each next one a period later, moved
 * to the median of the clusters' frames when most took part, so that a few drifting clusters are
 * matched to the nearest instant and the rig's own drift is followed. An input whose stream
 * starts again (a restarted sender, its timestamps from 0 again) joins at the next instant. Each
 * instant is given once: a cluster frame that comes after its instant was output is late, one
 * beyond the tolerance of every instant is unmatched; both are dropped and counted in
 * #tifuse:stats.
 *
 * Live pipelines: the element outputs at the frame rate with whatever clusters arrived by the
 * deadline (the frame's running time plus the upstream latency, the tolerance and
 * #GstAggregator:latency); a missing or late cluster never stalls it. Missing frames are counted
 * in #tifuse:stats and the first one of each input posts a warning. Pads may be requested and
 * released while playing. Without live sources it waits for every input.
 *
 * ## Example launch lines
 *
 * Three clusters of the studio's true depth fused into one PLY file per frame:
 * |[
 * gst-launch-1.0 tifuse name=f ! tiplyenc ! multifilesink location=cloud-%04d.ply \
 *   tistudiosrc cluster=0 output=rgbd num-buffers=30 ! f.sink_0 \
 *   tistudiosrc cluster=1 output=rgbd num-buffers=30 ! f.sink_1 \
 *   tistudiosrc cluster=2 output=rgbd num-buffers=30 ! f.sink_2
 * ]|
 *
 * Two opposite clusters' titrinocular depth, on a 6 mm grid with outliers removed:
 * |[
 * gst-launch-1.0 tifuse name=f voxel-size=0.006 outlier-removal=true ! fakesink \
 *   tistudiosrc cluster=0 empty-frames=10 ! titrinocular ! queue ! f.sink_0 \
 *   tistudiosrc cluster=6 empty-frames=10 ! titrinocular ! queue ! f.sink_1
 * ]|
 *
 * See also: #titrinocular, #tirgbddec, #tistudiosrc, #tiskeltrack, #tiskelenc, #tiplyenc
 */
#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/rgbd_frame.h"
#include "element_class.h"
#include "elements.h"
#include "fuse_properties.h"
#include "fusion/frame_selection.h"
#include "fusion/fusion.h"
#include "gst/aggregator_time.h"
#include "gst/buffer_views.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/meta_copy.h"
#include "gst/object_lock.h"
#include "gst/pad_list.h"
#include "gst/pad_template.h"
#include "gst/state_pad.h"
#include "gst/structure_builder.h"
#include "gst/timing.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_fuse_debug);
#define GST_CAT_DEFAULT ti_fuse_debug

// ---------------------------------------------------------------------------------------------
// The input pad: one cluster's stream.

namespace {

using ti::gst::BufferPtr;
using ti::gst::clock_text;
using ti::gst::frame_period;
using ti::gst::pad_text;

struct PadState {
  static constexpr const char* kPadTypeName = "TiFusePad";
  // Set on the aggregator's thread by the caps event (serialized: it applies to the buffers
  // queued after it).
  std::optional<ti::gst::ClusterStreamInfo> info;
  std::shared_ptr<const ti::fusion::BackProjection> projection;
  // Built on the input's streaming thread when its caps arrive (undistorting every pixel takes
  // a while), taken over by the aggregator's thread with the caps event. Guarded by the pad's
  // object lock.
  std::shared_ptr<const ti::fusion::BackProjection> prepared;
  bool seen = false;     // has given a frame since the start
  bool in_last = false;  // took part in the last fused frame
  // A new stream after frames (a restarted sender): its first frame decides `offset`, added to
  // its running times so that it joins at the next instant.
  bool rejoining = false;
  GstClockTime offset = 0;
  // Guarded by the pad's object lock (read by the stats property).
  guint64 frames = 0, late = 0, unmatched = 0;
  ti::gst::MissingFrames missing;  // the first one posts a warning
};

using FusePad = ti::gst::StatePad<PadState>;
using PadRef = ti::gst::PadRef<FusePad>;

}  // namespace

// ---------------------------------------------------------------------------------------------
// The element.

#define TI_TYPE_FUSE (ti_fuse_get_type())
G_DECLARE_FINAL_TYPE(TiFuse, ti_fuse, TI, FUSE, GstAggregator)

namespace {

constexpr guint64 kDefaultTolerance = 0;  // half a frame
// Without a known frame rate: the tolerance, and how far a live timeout without any frame moves
// the deadline on.
constexpr GstClockTime kFallbackTolerance = 10 * GST_MSECOND;
constexpr GstClockTime kFallbackPeriod = 100 * GST_MSECOND;

// Running state from start() to stop(), used by the aggregator's thread only.
struct State {
  State(const ti::fusion::FusionSettings& settings, guint64 tolerance)
      : fuser(settings), tolerance_setting(tolerance) {}
  ti::fusion::Fuser fuser;
  guint64 tolerance_setting;                         // the property when the element started
  bool have_input_caps = false;                      // some input has given its caps
  int fps_n = 0, fps_d = 1;                          // of the first input that has a frame rate
  ti::fusion::CaptureInstants instants;              // the rig's capture instants
  std::optional<ti::fusion::CropBox> rig_workspace;  // the first input's caps workspace
  bool discont = true;
  ti::core::PointCloud cloud;
};

struct Impl {
  ti::fusion::FusionSettings settings;  // guarded by the object lock
  // Why the last crop-box value was refused ("" when it was not); guarded by the object lock.
  std::string crop_error;
  // crop-box=rig: crop to the workspace the inputs' caps carry (none without one); guarded by
  // the object lock.
  bool crop_from_rig = true;
  bool started = false;  // between start() and stop(); guarded by the object lock
  guint64 tolerance = kDefaultTolerance;
  ti::fusion::FusionTotals stats;  // guarded by the object lock
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;
guint prop_crop_box = 0;  // parsed by ti_fuse_set_property before it takes the lock

}  // namespace

struct _TiFuse {
  GstAggregator parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiFuse, ti_fuse, GST_TYPE_AGGREGATOR)
GST_ELEMENT_REGISTER_DEFINE(tifuse, "tifuse", GST_RANK_NONE, TI_TYPE_FUSE)

static GstClockTime tolerance_of(const State& st) {
  if (st.tolerance_setting > 0)
    return st.tolerance_setting;
  const GstClockTime period = frame_period(st.fps_n, st.fps_d);
  return GST_CLOCK_TIME_IS_VALID(period) ? period / 2 : kFallbackTolerance;
}

static gboolean ti_fuse_start(GstAggregator* agg) {
  TiFuse* self = TI_FUSE(agg);
  GST_OBJECT_LOCK(self);
  const ti::fusion::FusionSettings settings = self->impl->settings;
  const std::string crop_error = self->impl->crop_error;
  const guint64 tolerance = self->impl->tolerance;
  self->impl->stats = {};
  GST_OBJECT_UNLOCK(self);
  if (!crop_error.empty()) {
    GST_ELEMENT_ERROR(self, LIBRARY, SETTINGS, ("%s", crop_error.c_str()), (nullptr));
    return FALSE;
  }
  try {
    self->impl->state.emplace(settings, tolerance);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, SETTINGS, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  ti::gst::with_lock(self, [&] { self->impl->started = true; });
  for (const PadRef& pad : ti::gst::sink_pads<FusePad>(GST_ELEMENT(self))) {
    const ti::gst::ObjectLock lock(pad.get());
    PadState& p = pad->state();
    p.seen = p.in_last = p.rejoining = false;
    p.offset = 0;
    p.frames = p.late = p.unmatched = 0;
    p.missing = {};
  }
  gst_aggregator_set_latency(agg, tolerance_of(*self->impl->state),
                             tolerance_of(*self->impl->state));
  return TRUE;
}

static gboolean ti_fuse_stop(GstAggregator* agg) {
  TiFuse* self = TI_FUSE(agg);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->started = false;
  }
  self->impl->state.reset();
  return TRUE;
}

static GstFlowReturn ti_fuse_flush(GstAggregator* agg) {
  TiFuse* self = TI_FUSE(agg);
  if (self->impl->state) {
    self->impl->state->instants.reset();
    self->impl->state->discont = true;
  }
  {
    const ti::gst::ObjectLock lock(self);
    GST_AGGREGATOR_PAD(GST_AGGREGATOR_SRC_PAD(agg))->segment.position = GST_CLOCK_TIME_NONE;
  }
  return GST_FLOW_OK;
}

// The caps an input may take: checked on its streaming thread, so that a wrong one fails at once.
static GstFlowReturn ti_fuse_sink_event_pre_queue(GstAggregator* agg, GstAggregatorPad* pad,
                                                  GstEvent* event) {
  TiFuse* self = TI_FUSE(agg);
  if (GST_EVENT_TYPE(event) == GST_EVENT_CAPS) {
    GstCaps* caps = nullptr;
    gst_event_parse_caps(event, &caps);
    try {
      const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(caps);
      const ti::core::Camera& ref = info.cluster.camera(ti::core::CameraRole::kReference);
      PadState& p = FusePad::of(pad)->state();
      const bool have =
          ti::gst::with_lock(pad, [&] { return p.prepared && p.prepared->camera() == ref; });
      if (!have) {
        auto projection = std::make_shared<const ti::fusion::BackProjection>(ref);
        const ti::gst::ObjectLock lock(pad);
        p.prepared = std::move(projection);
      }
    } catch (const std::exception& e) {
      const std::string name = pad_text(pad);
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s: %s", name.c_str(), e.what()),
                        ("refused caps %" GST_PTR_FORMAT, caps));
      gst_event_unref(event);
      return GST_FLOW_NOT_NEGOTIATED;
    }
  }
  return GST_AGGREGATOR_CLASS(ti_fuse_parent_class)->sink_event_pre_queue(agg, pad, event);
}

// Serialized events, on the aggregator's thread, in order with the buffers.
static gboolean ti_fuse_sink_event(GstAggregator* agg, GstAggregatorPad* pad, GstEvent* event) {
  TiFuse* self = TI_FUSE(agg);
  if (GST_EVENT_TYPE(event) == GST_EVENT_STREAM_START) {
    // A new stream on an input that gave frames: a restarted sender rejoins (peek_head).
    PadState& p = FusePad::of(pad)->state();
    p.rejoining = p.seen;
    p.offset = 0;
  }
  if (GST_EVENT_TYPE(event) == GST_EVENT_CAPS && self->impl->state) {
    GstCaps* caps = nullptr;
    gst_event_parse_caps(event, &caps);
    PadState& p = FusePad::of(pad)->state();
    try {
      ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(caps);
      const ti::core::Camera& ref = info.cluster.camera(ti::core::CameraRole::kReference);
      if (!p.projection || !(p.projection->camera() == ref)) {
        std::shared_ptr<const ti::fusion::BackProjection> prepared =
            ti::gst::locked_copy(pad, p.prepared);
        p.projection = prepared && prepared->camera() == ref
                           ? std::move(prepared)
                           : std::make_shared<const ti::fusion::BackProjection>(ref);
      }
      State& st = *self->impl->state;
      // A new or moved camera changes the output caps' views.
      bool reconfigure = !st.have_input_caps || !p.info ||
                         !(p.info->cluster.camera(ti::core::CameraRole::kReference) == ref);
      st.have_input_caps = true;
      if (st.fps_n == 0 && info.framerate.num > 0) {
        st.fps_n = info.framerate.num;
        st.fps_d = info.framerate.den;
        st.instants.set_rate(st.fps_n, st.fps_d);
        const GstClockTime tol = tolerance_of(st);
        gst_aggregator_set_latency(agg, tol, tol);
        reconfigure = true;
      }
      // The output caps (update_src_caps) carry the frame rate.
      if (reconfigure)
        gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg));
      GST_DEBUG_OBJECT(pad, "cluster %d, %dx%d", info.cluster.id, info.width, info.height);
      if (!st.rig_workspace && info.workspace) {
        st.rig_workspace = ti::fusion::crop_box_of(*info.workspace);
        GST_INFO_OBJECT(pad, "cropping to the rig's workspace %s",
                        ti::gst::format_workspace(*info.workspace).c_str());
      }
      p.info = std::move(info);
    } catch (const std::exception& e) {
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s: %s", pad_text(pad).c_str(), e.what()),
                        (nullptr));
      gst_event_unref(event);
      return FALSE;
    }
  }
  return GST_AGGREGATOR_CLASS(ti_fuse_parent_class)->sink_event(agg, pad, event);
}

// application/x-ti-cloud with the frame rate of the first input that has one, once some input
// has given its caps, and the inputs' reference cameras as `views` (ordered by cluster id).
static GstFlowReturn ti_fuse_update_src_caps(GstAggregator* agg, GstCaps* downstream,
                                             GstCaps** ret) {
  TiFuse* self = TI_FUSE(agg);
  *ret = nullptr;
  State* st = self->impl->state ? &*self->impl->state : nullptr;
  if (!st || !st->have_input_caps)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  GstCaps* caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, {st->fps_n, st->fps_d});
  std::vector<ti::core::Cluster> clusters;
  for (const PadRef& p : ti::gst::sink_pads<FusePad>(GST_ELEMENT(self)))
    if (const auto& info = p->state().info)
      clusters.push_back(info->cluster);
  try {
    ti::gst::set_cluster_views(caps, clusters);
  } catch (const std::exception& e) {
    gst_caps_unref(caps);
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("Cannot describe the inputs' cameras: %s", e.what()), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  return ti::gst::offer_src_caps(agg, caps, downstream, ret,
                                 std::string(ti::gst::kCloudMediaType) + " at " +
                                     std::to_string(st->fps_n) + "/" + std::to_string(st->fps_d));
}

// The frame at the head of the input's queue (left there). GAP buffers, frames outside the
// segment, late frames (for an instant already given) and frames of no instant (between two,
// beyond the tolerance of both) are dropped and counted (ti::fusion::CaptureInstants::fate).
static std::optional<ti::gst::TimedFrame> peek_head(const PadRef& p, const State& st,
                                                    GstClockTime tolerance) {
  PadState& s = p->state();
  auto in_time = [&](const ti::gst::TimedFrame& f) {
    if (s.rejoining) {
      s.rejoining = false;
      s.offset = st.instants.rejoin_offset(f.running_time, tolerance);
      if (s.offset > 0)
        GST_INFO_OBJECT(p.get(),
                        "a new stream: its running times move on by %" GST_TIME_FORMAT
                        " to join at the next instant",
                        GST_TIME_ARGS(s.offset));
    }
    const GstClockTime rt = f.running_time + s.offset;
    const ti::fusion::FrameFate fate = st.instants.fate(rt, tolerance, s.in_last);
    if (fate == ti::fusion::FrameFate::kKeep)
      return true;
    const bool late = fate == ti::fusion::FrameFate::kLate;
    GST_DEBUG_OBJECT(p.get(), "dropping a frame at %" GST_TIME_FORMAT ": %s", GST_TIME_ARGS(rt),
                     late ? "late" : "no capture instant within the tolerance");
    const ti::gst::ObjectLock lock(p.get());
    (late ? s.late : s.unmatched)++;
    return false;
  };
  std::optional<ti::gst::TimedFrame> head =
      ti::gst::peek_timed(p->agg(), GST_CLOCK_TIME_NONE, "fused", in_time);
  if (head)
    head->running_time += s.offset;
  return head;
}

static void count_missing(TiFuse* self, const PadRef& p, GstClockTime at, GstClockTime tolerance) {
  PadState& s = p->state();
  if (!ti::gst::with_lock(p.get(), [&] { return s.missing.count(); }))
    return;
  const std::string name = pad_text(p->agg());
  const int cluster = s.info ? s.info->cluster.id : -1;
  GST_ELEMENT_WARNING(
      self, STREAM, FAILED,
      ("Fusing without cluster %d (%s): no frame within %s of the frame at %s", cluster,
       name.c_str(), clock_text(tolerance).c_str(), clock_text(at).c_str()),
      ("frames are fused without an input whenever it misses one; the stats "
       "property counts them per input"));
}

// The inputs' head frames (left queued) and the fused frame they make, if any.
struct Selection {
  std::vector<std::optional<ti::gst::TimedFrame>> heads;
  std::vector<std::optional<std::uint64_t>> times;  // the heads' running times
  std::optional<ti::fusion::FrameSelection> frame;
  std::size_t inputs = 0;  // inputs that have a frame or may still deliver one
  bool all_eos = true;     // every input has ended
  bool waiting = false;    // some input has no frame yet, but may still deliver one
};

// Peeks at every input's head frame and selects the fused frame.
static Selection select_heads(const std::vector<PadRef>& pads, const State& st,
                              GstClockTime tolerance) {
  Selection sel;
  sel.heads.resize(pads.size());
  sel.times.resize(pads.size());
  for (std::size_t i = 0; i < pads.size(); ++i) {
    sel.heads[i] = peek_head(pads[i], st, tolerance);
    if (sel.heads[i])
      sel.times[i] = sel.heads[i]->running_time;
    const bool eos = !sel.heads[i] && gst_aggregator_pad_is_eos(pads[i]->agg());
    sel.all_eos = sel.all_eos && eos;
    sel.waiting = sel.waiting || (!sel.heads[i] && !eos);
    sel.inputs += eos ? 0 : 1;
  }
  sel.frame = st.instants.select(sel.times, tolerance);
  return sel;
}

// No frame to fuse: the end of the stream, more data needed, or (live, and none by the
// deadline) the deadline moved on by a frame.
static GstFlowReturn without_frame(TiFuse* self, const State& st, const std::vector<PadRef>& pads,
                                   const Selection& sel, bool timeout, GstClockTime tolerance) {
  GstAggregator* agg = GST_AGGREGATOR(self);
  if (!pads.empty() && sel.all_eos)
    return GST_FLOW_EOS;
  if (!timeout)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  // Live, and no frame by the deadline: the deadline moves on by a frame. The instant stays
  // the next one to give (nothing was given for it): frames of it that come later, on a machine
  // too slow to keep up with the sources, are still fused, once.
  const GstClockTime period = ti::gst::period_or(st.fps_n, st.fps_d, kFallbackPeriod);
  const GstClockTime position = ti::gst::output_running_time(agg);
  GST_DEBUG_OBJECT(self, "timeout without any frame at %" GST_TIME_FORMAT, GST_TIME_ARGS(position));
  for (const PadRef& p : pads)
    if (p->state().seen && !gst_aggregator_pad_is_eos(p->agg()))
      count_missing(self, p, position, tolerance);
  ti::gst::advance_output_running_time(agg, position + period);
  return GST_FLOW_OK;
}

// The members' frames, mapped for the fuser.
struct Members {
  std::vector<std::unique_ptr<ti::gst::RgbdBufferView>> maps;
  std::vector<ti::fusion::ClusterView> views;
  std::vector<std::size_t> index;  // each member's input in the pads
};

// Maps the members' frames; without a frame rate, `period` becomes a member's frame duration.
static Members map_members(const std::vector<PadRef>& pads, const Selection& sel,
                           GstClockTime& period) {
  Members m;
  for (std::size_t i = 0; i < pads.size(); ++i) {
    if (!sel.frame->members[i])
      continue;
    const PadState& s = pads[i]->state();
    if (!s.info || !s.projection)
      throw ti::core::Error(pad_text(pads[i]->agg()) + ": a frame before caps");
    try {
      m.maps.push_back(std::make_unique<ti::gst::RgbdBufferView>(sel.heads[i]->buffer.get(),
                                                                 s.info->width, s.info->height));
    } catch (const ti::core::Error& e) {
      throw ti::core::Error(pad_text(pads[i]->agg()) + ": " + e.what());
    }
    m.views.push_back(
        {s.projection.get(), &m.maps.back()->frame(), std::uint8_t(s.info->cluster.id)});
    m.index.push_back(i);
    if (!GST_CLOCK_TIME_IS_VALID(period)) {
      const GstClockTime d = GST_BUFFER_DURATION(sel.heads[i]->buffer.get());
      if (GST_CLOCK_TIME_IS_VALID(d) && d > 0)
        period = d;
    }
  }
  return m;
}

// Fuses the members into the state's cloud with the element's current settings.
static ti::fusion::FusionStats fuse_members(TiFuse* self, State& st, const Members& m) {
  ti::fusion::FusionSettings settings;
  bool crop_from_rig = false;
  {
    const ti::gst::ObjectLock lock(self);
    settings = self->impl->settings;
    crop_from_rig = self->impl->crop_from_rig;
  }
  if (crop_from_rig)
    settings.crop = st.rig_workspace;
  if (!(settings == st.fuser.settings()))
    st.fuser.set_settings(settings);
  ti::fusion::FusionStats fs;
  st.fuser.fuse(m.views, st.cloud, &fs);
  return fs;
}

// The fused cloud's buffer, with the first member's metas, and its PTS.
static std::pair<GstBuffer*, GstClockTime> output_buffer(GstAggregator* agg, State& st,
                                                         const Selection& sel, const Members& m,
                                                         GstClockTime period) {
  GstBuffer* out = ti::gst::cloud_to_buffer(st.cloud);
  GstBuffer* first = sel.heads[m.index.front()]->buffer.get();
  ti::gst::copy_tagless_metas(first, out);
  const GstClockTime pts = ti::gst::output_position_of(agg, sel.frame->time_ns);
  bool discont = st.discont;
  for (const std::size_t i : m.index)
    discont =
        discont || GST_BUFFER_FLAG_IS_SET(sel.heads[i]->buffer.get(), GST_BUFFER_FLAG_DISCONT);
  ti::gst::stamp_frame(out, pts, period, discont);
  st.discont = false;
  return {out, pts};
}

// Uses up the members' frames; counts the inputs that had none.
static void use_up_members(TiFuse* self, const std::vector<PadRef>& pads, const Selection& sel,
                           GstClockTime tolerance) {
  for (std::size_t i = 0; i < pads.size(); ++i) {
    PadState& s = pads[i]->state();
    s.in_last = sel.frame->members[i];
    if (sel.frame->members[i]) {
      gst_aggregator_pad_drop_buffer(pads[i]->agg());
      s.seen = true;
      {
        const ti::gst::ObjectLock lock(pads[i].get());
        s.frames++;
      }
    } else if (s.seen && !(gst_aggregator_pad_is_eos(pads[i]->agg()) && !sel.heads[i])) {
      count_missing(self, pads[i], sel.frame->time_ns, tolerance);
    }
  }
}

static GstFlowReturn fuse_frame(TiFuse* self, bool timeout) {
  GstAggregator* agg = GST_AGGREGATOR(self);
  if (!self->impl->state)
    return GST_FLOW_FLUSHING;
  State& st = *self->impl->state;
  const GstClockTime tolerance = tolerance_of(st);
  const std::vector<PadRef> pads = ti::gst::sink_pads<FusePad>(GST_ELEMENT(self));

  const Selection sel = select_heads(pads, st, tolerance);
  if (!sel.frame)
    return without_frame(self, st, pads, sel, timeout, tolerance);
  const GstClockTime time_ns = sel.frame->time_ns;
  // Without a deadline, wait for every input that may still deliver this frame.
  if (!timeout && sel.waiting)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  if (timeout && time_ns > gst_aggregator_simple_get_next_time(agg) + tolerance) {
    // The deadline that passed was for an earlier instant that no input had: this one gets its
    // own deadline before any input is given up.
    st.instants.skip_to(time_ns);
    ti::gst::advance_output_running_time(agg, time_ns);
    return GST_FLOW_OK;
  }

  GstClockTime period = frame_period(st.fps_n, st.fps_d);
  // Map the members' frames and fuse them.
  Members members = map_members(pads, sel, period);
  const ti::fusion::FusionStats fs = fuse_members(self, st, members);
  const auto [out, pts] = output_buffer(agg, st, sel, members, period);
  members.maps.clear();
  use_up_members(self, pads, sel, tolerance);
  st.instants.given(*sel.frame, sel.times, sel.inputs);

  if (gst_pad_check_reconfigure(GST_AGGREGATOR_SRC_PAD(agg))) {
    gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg));
    if (!gst_aggregator_negotiate(agg)) {
      gst_buffer_unref(out);
      return GST_FLOW_NOT_NEGOTIATED;
    }
  }
  ti::gst::with_lock(self, [&] { self->impl->stats += fs; });
  GST_LOG_OBJECT(self, "frame at %" GST_TIME_FORMAT ": %zu clusters, %zu points",
                 GST_TIME_ARGS(time_ns), fs.clusters, fs.points);
  gst_aggregator_selected_samples(agg, pts, GST_CLOCK_TIME_NONE, period, nullptr);
  const std::optional<std::uint64_t> next = st.instants.next_ns();
  ti::gst::advance_output_running_time(agg, next ? *next
                                            : GST_CLOCK_TIME_IS_VALID(period)
                                                ? time_ns + period
                                                : time_ns + tolerance);
  return gst_aggregator_finish_buffer(agg, out);
}

static GstFlowReturn ti_fuse_aggregate(GstAggregator* agg, gboolean timeout) {
  TiFuse* self = TI_FUSE(agg);
  try {
    return fuse_frame(self, timeout);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Cannot fuse the cluster frames: %s", e.what()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
}

// Every change is checked with the other settings (ti::fusion::validate): a refused one keeps
// the settings as they were and warns, outside the lock. The crop box is parsed before the lock.
static void ti_fuse_set_property(GObject* object, guint id, const GValue* value,
                                 GParamSpec* pspec) {
  TiFuse* self = TI_FUSE(object);
  Impl& impl = *self->impl;
  ti::fusion::CropSetting crop;
  std::string crop_error, refused;
  if (id == prop_crop_box) {
    const char* text = g_value_get_string(value);
    try {
      crop = ti::fusion::parse_crop_setting(text ? text : "");
    } catch (const std::exception& e) {
      crop_error = e.what();
    }
  }
  bool known = true;
  {
    const ti::gst::ObjectLock lock(self);
    const ti::fusion::FusionSettings before = impl.settings;
    if (id != prop_crop_box) {
      known = properties.set(impl, id, value);
    } else if (crop_error.empty()) {
      impl.crop_error.clear();
      impl.crop_from_rig = crop.from_rig;
      impl.settings.crop = crop.box;
    } else if (impl.started) {
      // While running: a warning, and the old box stays. Before the start: the start fails.
      refused = crop_error + "; keeping the crop box as it was";
    } else {
      impl.crop_error = crop_error;
    }
    if (known && crop_error.empty()) {
      try {
        ti::fusion::validate(impl.settings);
      } catch (const std::exception& e) {
        impl.settings = before;
        refused = std::string(e.what()) + "; keeping the settings as they were";
      }
    }
  }
  if (!known)
    G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  if (!refused.empty())
    GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS, ("%s", refused.c_str()), (nullptr));
}

// The stats: the element's, then every input's (under the pad's lock).
static void get_stats(GObject* object, GValue* value) {
  TiFuse* self = TI_FUSE(object);
  const ti::fusion::FusionTotals st = ti::gst::locked_copy(self, self->impl->stats);
  GstStructure* stats = ti::gst::StructureBuilder("application/x-ti-fuse-stats")
                            .set("frames", guint64(st.frames))
                            .set("points-last", guint64(st.last_points))
                            .set("points-mean", st.mean(double(st.points)))
                            .set("clusters-mean", st.mean(double(st.clusters)))
                            .set("depth-pixels-mean", st.mean(double(st.depth_pixels)))
                            .set("cropped-mean", st.mean(double(st.cropped)))
                            .set("outliers-mean", st.mean(double(st.outliers)))
                            .set("cpu-ms-mean", st.mean(st.cpu_ms))
                            .take();
  guint64 missing = 0, late = 0, unmatched = 0;
  for (const PadRef& p : ti::gst::sink_pads<FusePad>(GST_ELEMENT(self))) {
    const auto [m, l, u, f] = ti::gst::with_lock(p.get(), [&] {
      const PadState& s = p->state();
      return std::tuple(s.missing.frames, s.late, s.unmatched, s.frames);
    });
    missing += m;
    late += l;
    unmatched += u;
    const std::string name = pad_text(p->agg());
    ti::gst::Fields(stats)
        .set("frames-" + name, guint64(f))
        .set("missing-" + name, guint64(m))
        .set("late-" + name, guint64(l))
        .set("unmatched-" + name, guint64(u));
  }
  ti::gst::Fields(stats)
      .set("missing", guint64(missing))
      .set("late", guint64(late))
      .set("unmatched", guint64(unmatched));
  g_value_take_boxed(value, stats);
}

static void ti_fuse_class_init(TiFuseClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstAggregatorClass* agg_class = GST_AGGREGATOR_CLASS(klass);
  gobject_class->set_property = ti_fuse_set_property;
  gobject_class->get_property = ti::plugin::get_table_property<TiFuse, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiFuse, &ti_fuse_parent_class>;
  agg_class->start = ti_fuse_start;
  agg_class->stop = ti_fuse_stop;
  agg_class->flush = ti_fuse_flush;
  agg_class->sink_event_pre_queue = ti_fuse_sink_event_pre_queue;
  agg_class->sink_event = ti_fuse_sink_event;
  agg_class->update_src_caps = ti_fuse_update_src_caps;
  agg_class->aggregate = ti_fuse_aggregate;
  agg_class->get_next_time = gst_aggregator_simple_get_next_time;

  prop_crop_box =
      ti::plugin::install_fusion_properties(properties, gobject_class, &Impl::crop_from_rig);
  properties.add(
      gobject_class,
      g_param_spec_uint64("tolerance", "Tolerance",
                          "Largest difference in running time (ns) between a cluster frame and "
                          "the capture instant it is fused at (the nearest); farther frames are "
                          "dropped and counted (stats: unmatched); 0 = half a frame (10 ms while "
                          "the frame rate is unknown). Added to the latency; at most 10 s",
                          0, 10 * GST_SECOND, kDefaultTolerance, ti::plugin::kReadyOnly),
      [](Impl& impl, const GValue* value) { impl.tolerance = g_value_get_uint64(value); },
      [](const Impl& impl, GValue* value) { g_value_set_uint64(value, impl.tolerance); });
  properties.add_read_only_unlocked(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last start: frames, points-last, points-mean, clusters-mean, "
                         "depth-pixels-mean, cropped-mean, outliers-mean, cpu-ms-mean (fusion "
                         "CPU time per frame), missing, late and unmatched (cluster frames "
                         "dropped for lying beyond the tolerance of every capture instant; all "
                         "inputs), and per input frames-sink_N, missing-sink_N, late-sink_N, "
                         "unmatched-sink_N",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      get_stats);

  ti::gst::add_pad_template(element_class, "sink_%u", GST_PAD_SINK, GST_PAD_REQUEST,
                            ti::gst::kRgbdTemplateCaps, FusePad::type());
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            ti::gst::kCloudTemplateCaps, GST_TYPE_AGGREGATOR_PAD);
  ti::plugin::set_metadata(
      element_class, "Point cloud fusion", "Filter/Converter/Video",
      "Fuses the depth and colour maps of camera clusters into one coloured point cloud: "
      "back-projection with the calibration in the caps, workspace crop, voxel merge of "
      "overlapping clusters and optional outlier removal");
  GST_DEBUG_CATEGORY_INIT(ti_fuse_debug, "tifuse", 0, "Point cloud fusion");
}

static void ti_fuse_init(TiFuse* self) {
  self->impl = new Impl();
  self->impl->settings = ti::plugin::fuse_default_settings();
}
