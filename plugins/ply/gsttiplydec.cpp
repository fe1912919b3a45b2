/**
 * SECTION:element-tiplydec
 * @title: tiplydec
 *
 * Reads PLY files (application/x-ply) into point clouds (application/x-ti-cloud). Accepts ASCII,
 * binary little- and big-endian PLY; x, y, z of any numeric type; colour as red/green/blue (or
 * r/g/b) uchar, ushort or float in [0, 1], or PCL's packed rgb; an optional integer `cluster`
 * property. Other properties and elements (faces, PCL's camera element) are skipped. Points
 * without colour are white.
 *
 * By default every input buffer is one whole file, as multifilesrc delivers them; with
 * #tiplydec:frame-per-buffer=false the input is a byte stream (for example from filesrc) holding
 * one or more files back to back. A truncated file, a count that the data cannot hold, missing
 * x/y/z or bytes after the declared data are a stream error naming the problem.
 *
 * Output buffers keep the input timestamps; when the input has none and the caps carry a frame
 * rate, timestamps are counted from 0 at that rate.
 *
 * ## Example pipelines
 * |[
 * gst-launch-1.0 multifilesrc location=frame%05d.ply caps="application/x-ply,framerate=15/1" ! \
 *     tiplydec ! tiplyenc ! multifilesink location=copy%05d.ply
 * gst-launch-1.0 filesrc location=cloud.ply ! tiplydec frame-per-buffer=false ! fakesink
 * ]|
 */
#include <gst/base/gstadapter.h>
#include <gst/gst.h>

#include <algorithm>
#include <exception>
#include <string>

#include "core/error.h"
#include "core/ply.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/scoped_map.h"

GST_DEBUG_CATEGORY_STATIC(ti_ply_dec_debug);
#define GST_CAT_DEFAULT ti_ply_dec_debug

#define TI_TYPE_PLY_DEC (ti_ply_dec_get_type())
G_DECLARE_FINAL_TYPE(TiPlyDec, ti_ply_dec, TI, PLY_DEC, GstElement)

namespace {

constexpr gboolean kDefaultFramePerBuffer = TRUE;

enum { PROP_0, PROP_FRAME_PER_BUFFER, PROP_STATS };

struct Settings {
  bool frame_per_buffer = kDefaultFramePerBuffer;
};

struct Stats {
  guint64 files = 0, points = 0, bytes_in = 0;
};

// Streaming state; touched only from the streaming thread (chain and serialized events).
struct Stream {
  ti::gst::Framerate framerate;
  bool caps_sent = false;
  bool segment_sent = false;
  guint64 frames_out = 0;
  // Accumulating mode: do not parse again before the adapter holds this many bytes.
  std::size_t next_attempt = 0;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  Stream stream;
  GstAdapter* adapter = gst_adapter_new();
  ~Impl() { g_object_unref(adapter); }
};

bool is_blank(const std::uint8_t* p, std::size_t n) {
  return std::all_of(
      p, p + n, [](std::uint8_t c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; });
}

}  // namespace

struct _TiPlyDec {
  GstElement parent;
  GstPad* sinkpad;
  GstPad* srcpad;
  Impl* impl;
};

G_DEFINE_TYPE(TiPlyDec, ti_ply_dec, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE(tiplydec, "tiplydec", GST_RANK_PRIMARY, TI_TYPE_PLY_DEC)

static bool ti_ply_dec_frame_per_buffer(TiPlyDec* self) {
  GST_OBJECT_LOCK(self);
  const bool v = self->impl->settings.frame_per_buffer;
  GST_OBJECT_UNLOCK(self);
  return v;
}

static void ti_ply_dec_reset(TiPlyDec* self) {
  gst_adapter_clear(self->impl->adapter);
  self->impl->stream.next_attempt = 0;
}

static void ti_ply_dec_ensure_caps(TiPlyDec* self) {
  Stream& st = self->impl->stream;
  if (st.caps_sent)
    return;
  g_autoptr(GstCaps) caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, st.framerate);
  gst_pad_push_event(self->srcpad, gst_event_new_caps(caps));
  st.caps_sent = true;
}

// Sends a TIME segment before the first cloud when upstream's segment was not in TIME.
static void ti_ply_dec_ensure_segment(TiPlyDec* self) {
  Stream& st = self->impl->stream;
  if (!st.segment_sent) {
    GstSegment segment;
    gst_segment_init(&segment, GST_FORMAT_TIME);
    gst_pad_push_event(self->srcpad, gst_event_new_segment(&segment));
    st.segment_sent = true;
  }
}

// Wraps a decoded cloud in a buffer, timestamps it and pushes it.
static GstFlowReturn ti_ply_dec_push(TiPlyDec* self, ti::core::PointCloud&& cloud, GstClockTime pts,
                                     GstClockTime duration, std::size_t bytes) {
  Stream& st = self->impl->stream;
  ti_ply_dec_ensure_caps(self);
  ti_ply_dec_ensure_segment(self);
  GstBuffer* out = ti::gst::cloud_to_buffer(cloud);
  if (!GST_CLOCK_TIME_IS_VALID(pts) && st.framerate.num > 0) {
    pts = gst_util_uint64_scale(st.frames_out, GST_SECOND * st.framerate.den, st.framerate.num);
    duration = gst_util_uint64_scale(GST_SECOND, st.framerate.den, st.framerate.num);
  }
  GST_BUFFER_PTS(out) = pts;
  GST_BUFFER_DURATION(out) = duration;
  GST_BUFFER_OFFSET(out) = st.frames_out;
  st.frames_out++;
  GST_OBJECT_LOCK(self);
  self->impl->stats.files++;
  self->impl->stats.points += cloud.size();
  self->impl->stats.bytes_in += bytes;
  GST_OBJECT_UNLOCK(self);
  GST_LOG_OBJECT(self, "file %" G_GUINT64_FORMAT ": %zu points from %zu bytes", st.frames_out - 1,
                 cloud.size(), bytes);
  return gst_pad_push(self->srcpad, out);
}

static void ti_ply_dec_post_error(TiPlyDec* self, const std::string& what) {
  GST_ELEMENT_ERROR(self, STREAM, DECODE,
                    ("Cannot decode PLY file %" G_GUINT64_FORMAT ": %s",
                     self->impl->stream.frames_out, what.c_str()),
                    (nullptr));
}

// One buffer = one file.
static GstFlowReturn ti_ply_dec_decode_buffer(TiPlyDec* self, GstBuffer* in) {
  ti::core::PlyReadResult r;
  std::size_t size = 0;
  bool trailing = false;
  {
    const ti::gst::ScopedBufferMap map(in);
    if (!map.ok()) {
      GST_ELEMENT_ERROR(self, STREAM, DECODE, ("Cannot map the input buffer"), (nullptr));
      return GST_FLOW_ERROR;
    }
    const auto bytes = map.bytes();
    size = bytes.size();
    r = ti::core::read_ply(bytes, true);
    if (r.status == ti::core::PlyStatus::kComplete)
      trailing = !is_blank(bytes.data() + r.consumed, size - r.consumed);
  }
  if (r.status != ti::core::PlyStatus::kComplete) {
    ti_ply_dec_post_error(self, r.error);
    return GST_FLOW_ERROR;
  }
  if (trailing) {
    ti_ply_dec_post_error(self, std::to_string(size - r.consumed) +
                                    " bytes follow the data the header declares (a wrong count?)");
    return GST_FLOW_ERROR;
  }
  return ti_ply_dec_push(self, std::move(r.cloud), GST_BUFFER_PTS(in), GST_BUFFER_DURATION(in),
                         size);
}

// Drops blank bytes (between files in a byte stream) from the front of the adapter; returns
// the bytes left.
static std::size_t ti_ply_dec_skip_blanks(GstAdapter* adapter) {
  std::size_t avail = gst_adapter_available(adapter);
  while (avail > 0) {
    std::size_t blank = 0;
    const std::size_t n = std::min<std::size_t>(avail, 4096);
    {
      const ti::gst::ScopedAdapterMap map(adapter, n);
      const auto bytes = map.bytes();
      while (blank < bytes.size() && is_blank(bytes.data() + blank, 1))
        ++blank;
    }
    if (blank == 0)
      break;
    gst_adapter_flush(adapter, blank);
    avail -= blank;
    if (blank < n)
      break;
  }
  return avail;
}

// Byte stream: decode every complete file in the adapter. At end of stream the rest must be a
// complete file too.
static GstFlowReturn ti_ply_dec_drain_adapter(TiPlyDec* self, bool end_of_stream) {
  Impl* impl = self->impl;
  while (true) {
    const std::size_t avail = ti_ply_dec_skip_blanks(impl->adapter);
    if (avail == 0)
      return GST_FLOW_OK;
    if (!end_of_stream && avail < impl->stream.next_attempt)
      return GST_FLOW_OK;

    const GstClockTime pts = gst_adapter_prev_pts(impl->adapter, nullptr);
    ti::core::PlyReadResult r;
    {
      const ti::gst::ScopedAdapterMap map(impl->adapter, avail);
      r = ti::core::read_ply(map.bytes(), end_of_stream);
    }
    GST_DEBUG_OBJECT(self, "parsed %zu buffered bytes: status %d, consumed %zu, at least %zu",
                     avail, static_cast<int>(r.status), r.consumed, r.min_bytes);
    switch (r.status) {
      case ti::core::PlyStatus::kNeedMore:
        // Wait for the declared size when the header tells it (exact for fixed-size binary
        // elements); otherwise grow geometrically, which keeps re-parsing linear overall.
        impl->stream.next_attempt = r.min_bytes > avail ? r.min_bytes : 2 * avail;
        return GST_FLOW_OK;
      case ti::core::PlyStatus::kError:
        ti_ply_dec_post_error(self, r.error);
        return GST_FLOW_ERROR;
      case ti::core::PlyStatus::kComplete: {
        gst_adapter_flush(impl->adapter, r.consumed);
        impl->stream.next_attempt = 0;
        const GstFlowReturn ret =
            ti_ply_dec_push(self, std::move(r.cloud), pts, GST_CLOCK_TIME_NONE, r.consumed);
        if (ret != GST_FLOW_OK)
          return ret;
        break;
      }
    }
  }
}

static GstFlowReturn ti_ply_dec_chain(GstPad* /*pad*/, GstObject* parent, GstBuffer* in) {
  TiPlyDec* self = TI_PLY_DEC(parent);
  const bool frame_per_buffer = ti_ply_dec_frame_per_buffer(self);
  // In byte-stream mode the adapter owns the buffer from here on.
  if (!frame_per_buffer)
    gst_adapter_push(self->impl->adapter, in);
  GstFlowReturn ret;
  try {
    ret = frame_per_buffer ? ti_ply_dec_decode_buffer(self, in)
                           : ti_ply_dec_drain_adapter(self, false);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("PLY decoding failed: %s", e.what()), (nullptr));
    ret = GST_FLOW_ERROR;
  }
  if (frame_per_buffer)
    gst_buffer_unref(in);
  return ret;
}

static gboolean ti_ply_dec_sink_event(GstPad* pad, GstObject* parent, GstEvent* event) {
  TiPlyDec* self = TI_PLY_DEC(parent);
  Stream& st = self->impl->stream;
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_CAPS: {
      GstCaps* caps = nullptr;
      gst_event_parse_caps(event, &caps);
      try {
        st.framerate = ti::gst::parse_framerate(caps);
      } catch (const ti::core::Error& e) {
        GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Unusable input caps: %s", e.what()), (nullptr));
        gst_event_unref(event);
        return FALSE;
      }
      gst_event_unref(event);
      st.caps_sent = false;
      ti_ply_dec_ensure_caps(self);
      return TRUE;
    }
    case GST_EVENT_SEGMENT: {
      const GstSegment* segment;
      gst_event_parse_segment(event, &segment);
      if (segment->format == GST_FORMAT_TIME) {
        st.segment_sent = true;
        return gst_pad_event_default(pad, parent, event);
      }
      // PLY files come from byte-oriented sources; clouds are timed.
      gst_event_unref(event);
      st.segment_sent = false;
      return TRUE;
    }
    case GST_EVENT_FLUSH_STOP:
      ti_ply_dec_reset(self);
      return gst_pad_event_default(pad, parent, event);
    case GST_EVENT_EOS:
      if (!ti_ply_dec_frame_per_buffer(self)) {
        GstFlowReturn ret;
        try {
          ret = ti_ply_dec_drain_adapter(self, true);
        } catch (const std::exception& e) {
          GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("PLY decoding failed: %s", e.what()),
                            (nullptr));
          ret = GST_FLOW_ERROR;
        }
        if (ret == GST_FLOW_ERROR) {
          gst_event_unref(event);
          return FALSE;
        }
      }
      return gst_pad_event_default(pad, parent, event);
    default:
      return gst_pad_event_default(pad, parent, event);
  }
}

static GstStateChangeReturn ti_ply_dec_change_state(GstElement* element,
                                                    GstStateChange transition) {
  TiPlyDec* self = TI_PLY_DEC(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    ti_ply_dec_reset(self);
    self->impl->stream = Stream();
    GST_OBJECT_LOCK(self);
    self->impl->stats = {};
    GST_OBJECT_UNLOCK(self);
  }
  GstStateChangeReturn ret =
      GST_ELEMENT_CLASS(ti_ply_dec_parent_class)->change_state(element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    ti_ply_dec_reset(self);
  return ret;
}

static void ti_ply_dec_set_property(GObject* object, guint id, const GValue* value,
                                    GParamSpec* pspec) {
  TiPlyDec* self = TI_PLY_DEC(object);
  GST_OBJECT_LOCK(self);
  switch (id) {
    case PROP_FRAME_PER_BUFFER:
      self->impl->settings.frame_per_buffer = g_value_get_boolean(value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_ply_dec_get_property(GObject* object, guint id, GValue* value, GParamSpec* pspec) {
  TiPlyDec* self = TI_PLY_DEC(object);
  GST_OBJECT_LOCK(self);
  switch (id) {
    case PROP_FRAME_PER_BUFFER:
      g_value_set_boolean(value, self->impl->settings.frame_per_buffer);
      break;
    case PROP_STATS: {
      const Stats& s = self->impl->stats;
      g_value_take_boxed(value,
                         gst_structure_new("application/x-ti-ply-dec-stats", "files", G_TYPE_UINT64,
                                           s.files, "points", G_TYPE_UINT64, s.points, "bytes-in",
                                           G_TYPE_UINT64, s.bytes_in, nullptr));
      break;
    }
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_ply_dec_finalize(GObject* object) {
  delete TI_PLY_DEC(object)->impl;
  G_OBJECT_CLASS(ti_ply_dec_parent_class)->finalize(object);
}

static void ti_ply_dec_class_init(TiPlyDecClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti_ply_dec_set_property;
  gobject_class->get_property = ti_ply_dec_get_property;
  gobject_class->finalize = ti_ply_dec_finalize;
  element_class->change_state = ti_ply_dec_change_state;

  g_object_class_install_property(
      gobject_class, PROP_FRAME_PER_BUFFER,
      g_param_spec_boolean(
          "frame-per-buffer", "Frame per buffer",
          "Each input buffer is one whole PLY file (as from multifilesrc); "
          "false: the input is a byte stream of files (as from filesrc)",
          kDefaultFramePerBuffer,
          (GParamFlags)(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY)));
  g_object_class_install_property(
      gobject_class, PROP_STATS,
      g_param_spec_boxed(
          "stats", "Statistics", "Counters since the last READY->PAUSED: files, points, bytes-in",
          GST_TYPE_STRUCTURE, (GParamFlags)(G_PARAM_READABLE | G_PARAM_STATIC_STRINGS)));

  g_autoptr(GstCaps) sink_caps = gst_caps_from_string(ti::gst::kPlyTemplateCaps);
  g_autoptr(GstCaps) src_caps = gst_caps_from_string(ti::gst::kCloudTemplateCaps);
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new("sink", GST_PAD_SINK, GST_PAD_ALWAYS, sink_caps));
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new("src", GST_PAD_SRC, GST_PAD_ALWAYS, src_caps));
  gst_element_class_set_static_metadata(element_class, "PLY point cloud decoder", "Codec/Decoder",
                                        "Reads PLY files (ASCII or binary) into point clouds",
                                        "teleimmersion project");
  GST_DEBUG_CATEGORY_INIT(ti_ply_dec_debug, "tiplydec", 0, "PLY point cloud decoder");
}

static void ti_ply_dec_init(TiPlyDec* self) {
  self->impl = new Impl();
  GstElementClass* klass = GST_ELEMENT_GET_CLASS(self);
  self->sinkpad =
      gst_pad_new_from_template(gst_element_class_get_pad_template(klass, "sink"), "sink");
  gst_pad_set_chain_function(self->sinkpad, ti_ply_dec_chain);
  gst_pad_set_event_function(self->sinkpad, ti_ply_dec_sink_event);
  gst_element_add_pad(GST_ELEMENT(self), self->sinkpad);
  self->srcpad = gst_pad_new_from_template(gst_element_class_get_pad_template(klass, "src"), "src");
  gst_pad_use_fixed_caps(self->srcpad);
  gst_element_add_pad(GST_ELEMENT(self), self->srcpad);
}
