/**
 * SECTION:element-tiplydec
 * @title: tiplydec
 *
 * Reads PLY files (application/x-ply) into point clouds (application/x-ti-cloud).
 *
 * Accepts ASCII, binary little- and big-endian PLY; x, y, z of any numeric type; colour as
 * red/green/blue (or r/g/b) uchar, ushort or float in [0, 1], or PCL's packed rgb; an optional
 * integer `cluster` property. Other properties and elements (faces, PCL's camera element) are
 * skipped. Points without colour are white. The accepted dialect in full: docs/ply.md.
 *
 * By default the input is a byte stream cut anywhere, as filesrc, a socket or multifilesrc
 * deliver it: one or more files back to back, each decoded as soon as its last byte arrives, of
 * any size up to #tiplydec:max-file-size. With #tiplydec:frame-per-buffer=true every input
 * buffer must be one whole file, and a buffer that is not is an error of its own (nothing is
 * carried over to the next). A truncated file, a count that the data cannot hold, missing x/y/z
 * or bytes after the declared data are a stream error naming the problem.
 *
 * Output buffers keep the timestamps of the input buffer their file starts at (and its duration
 * when the file is that whole buffer, as from multifilesrc). When the input has none and the caps
 * carry a frame rate, timestamps are counted from 0 at that rate and every buffer lasts one
 * frame. The first buffer after start or a flush is marked DISCONT.
 *
 * ## Example launch lines
 *
 * A numbered sequence of PLY files, one file a buffer at 15 frames/s, copied:
 * |[
 * gst-launch-1.0 multifilesrc location=frame%05d.ply caps="application/x-ply,framerate=15/1" ! \
 *     tiplydec ! tiplyenc ! multifilesink location=copy%05d.ply
 * ]|
 *
 * One PLY file, of any size:
 * |[
 * gst-launch-1.0 filesrc location=cloud.ply ! tiplydec ! fakesink
 * ]|
 *
 * See also: #tiplyenc, #tirender, #ticompare
 */
#include <gst/base/gstadapter.h>
#include <gst/gst.h>

#include <algorithm>
#include <exception>
#include <string>

#include "element_class.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "io/ply.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_ply_dec_debug);
#define GST_CAT_DEFAULT ti_ply_dec_debug

#define TI_TYPE_PLY_DEC (ti_ply_dec_get_type())
G_DECLARE_FINAL_TYPE(TiPlyDec, ti_ply_dec, TI, PLY_DEC, GstElement)

namespace {

constexpr gboolean kDefaultFramePerBuffer = FALSE;
constexpr guint64 kDefaultMaxFileSize = guint64{1} << 30;

struct Settings {
  bool frame_per_buffer = kDefaultFramePerBuffer;
  guint64 max_file_size = kDefaultMaxFileSize;
};

struct Stats {
  guint64 files = 0, points = 0, bytes_in = 0;
};

// Streaming state, reset on READY->PAUSED; touched only from the streaming thread (chain and
// serialized events).
struct Stream {
  Settings settings;  // snapshot taken when streaming starts
  ti::gst::Framerate framerate;
  bool caps_sent = false;
  bool segment_sent = false;
  guint32 segment_seqnum = GST_SEQNUM_INVALID;
  bool discont = true;
  GstClockTime next_pts = 0;  // for counted timestamps
  guint64 files_out = 0;
  // Byte-stream mode: do not parse again before the adapter holds this many bytes.
  std::size_t next_attempt = 0;
  // Byte-stream mode: the size and duration of the last input buffer when it started a file
  // (the adapter was empty), so that a file that is exactly that buffer keeps its duration.
  std::size_t whole_buffer_size = 0;
  GstClockTime whole_buffer_duration = GST_CLOCK_TIME_NONE;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  Stream stream;
  GstAdapter* adapter = gst_adapter_new();
  ~Impl() { g_object_unref(adapter); }
};

ti::plugin::PropertyTable<Impl> properties;

bool is_blank(std::uint8_t c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

}  // namespace

struct _TiPlyDec {
  GstElement parent;
  GstPad* sinkpad;
  GstPad* srcpad;
  Impl* impl;
};

G_DEFINE_TYPE(TiPlyDec, ti_ply_dec, GST_TYPE_ELEMENT)
// Rank NONE: decodebin would plug it and then find no decoder for its output (clouds are no
// raw format that decodebin exposes), so it is only ever named in a pipeline.
GST_ELEMENT_REGISTER_DEFINE(tiplydec, "tiplydec", GST_RANK_NONE, TI_TYPE_PLY_DEC)

static void ti_ply_dec_flush(TiPlyDec* self) {
  Stream& st = self->impl->stream;
  gst_adapter_clear(self->impl->adapter);
  st.next_attempt = 0;
  st.whole_buffer_size = 0;
  st.next_pts = 0;
  st.discont = true;
}

static bool ti_ply_dec_ensure_caps(TiPlyDec* self) {
  Stream& st = self->impl->stream;
  if (st.caps_sent)
    return true;
  g_autoptr(GstCaps) caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, st.framerate);
  st.caps_sent = gst_pad_push_event(self->srcpad, gst_event_new_caps(caps));
  return st.caps_sent;
}

// Sends a TIME segment before the first cloud when upstream's segment was not in TIME (PLY
// comes from byte-oriented sources; clouds are timed).
static void ti_ply_dec_ensure_segment(TiPlyDec* self) {
  Stream& st = self->impl->stream;
  if (st.segment_sent)
    return;
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  GstEvent* event = gst_event_new_segment(&segment);
  if (st.segment_seqnum != GST_SEQNUM_INVALID)
    gst_event_set_seqnum(event, st.segment_seqnum);
  gst_pad_push_event(self->srcpad, event);
  st.segment_sent = true;
}

// Input timestamps when there are any; otherwise counted at the frame rate.
static void ti_ply_dec_timestamp(Stream& st, GstClockTime& pts, GstClockTime& duration) {
  if (!GST_CLOCK_TIME_IS_VALID(duration) && st.framerate.num > 0)
    duration = gst_util_uint64_scale(GST_SECOND, st.framerate.den, st.framerate.num);
  if (!GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(duration))
    pts = st.next_pts;
  st.next_pts = GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(duration)
                    ? pts + duration
                    : GST_CLOCK_TIME_NONE;
}

// Wraps a decoded cloud in a buffer, timestamps it and pushes it.
static GstFlowReturn ti_ply_dec_push(TiPlyDec* self, ti::core::PointCloud&& cloud, GstClockTime pts,
                                     GstClockTime duration, std::size_t bytes) {
  Stream& st = self->impl->stream;
  if (!ti_ply_dec_ensure_caps(self)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Downstream refused application/x-ti-cloud caps"),
                      (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  ti_ply_dec_ensure_segment(self);
  GstBuffer* out = ti::gst::cloud_to_buffer(cloud);
  ti_ply_dec_timestamp(st, pts, duration);
  GST_BUFFER_PTS(out) = pts;
  GST_BUFFER_DURATION(out) = duration;
  GST_BUFFER_OFFSET(out) = st.files_out;
  if (st.discont) {
    GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_DISCONT);
    st.discont = false;
  }
  st.files_out++;
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.files++;
    self->impl->stats.points += cloud.size();
    self->impl->stats.bytes_in += bytes;
  }
  GST_LOG_OBJECT(self,
                 "file %" G_GUINT64_FORMAT ": %zu points from %zu bytes, pts %" GST_TIME_FORMAT,
                 st.files_out - 1, cloud.size(), bytes, GST_TIME_ARGS(pts));
  return gst_pad_push(self->srcpad, out);
}

static void ti_ply_dec_post_error(TiPlyDec* self, const std::string& what) {
  GST_ELEMENT_ERROR(self, STREAM, DECODE,
                    ("Cannot decode PLY file %" G_GUINT64_FORMAT ": %s",
                     self->impl->stream.files_out, what.c_str()),
                    (nullptr));
}

// One buffer = one file.
static GstFlowReturn ti_ply_dec_decode_buffer(TiPlyDec* self, GstBuffer* in) {
  ti::io::PlyReadResult r;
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
    r = ti::io::read_ply(bytes, true);
    if (r.status == ti::io::PlyStatus::kComplete)
      trailing = !std::all_of(bytes.begin() + r.consumed, bytes.end(), is_blank);
  }
  if (r.status != ti::io::PlyStatus::kComplete) {
    if (r.error.rfind("truncated", 0) == 0)
      r.error +=
          " (with frame-per-buffer=true each input buffer must hold one whole file; the "
          "default, frame-per-buffer=false, reads files cut anywhere, as from filesrc)";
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
      while (blank < bytes.size() && is_blank(bytes[blank]))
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
  Stream& st = impl->stream;
  const guint64 max_size = st.settings.max_file_size;
  while (true) {
    const std::size_t avail = ti_ply_dec_skip_blanks(impl->adapter);
    if (avail == 0)
      return GST_FLOW_OK;
    if (!end_of_stream && avail < st.next_attempt)
      return GST_FLOW_OK;

    guint64 distance = 0;
    GstClockTime pts = gst_adapter_prev_pts(impl->adapter, &distance);
    if (distance != 0)
      pts = GST_CLOCK_TIME_NONE;  // the file starts inside an input buffer
    ti::io::PlyReadResult r;
    {
      const ti::gst::ScopedAdapterMap map(impl->adapter, avail);
      r = ti::io::read_ply(map.bytes(), end_of_stream);
    }
    GST_DEBUG_OBJECT(self, "parsed %zu buffered bytes: status %d, consumed %zu, at least %zu",
                     avail, static_cast<int>(r.status), r.consumed, r.min_bytes);
    switch (r.status) {
      case ti::io::PlyStatus::kNeedMore:
        if (max_size > 0 && r.min_bytes > max_size) {
          ti_ply_dec_post_error(
              self, "the header declares at least " + std::to_string(r.min_bytes) +
                        " bytes, more than max-file-size (" + std::to_string(max_size) + ")");
          return GST_FLOW_ERROR;
        }
        if (max_size > 0 && avail > max_size) {
          ti_ply_dec_post_error(self, "no complete PLY file in " + std::to_string(avail) +
                                          " bytes, more than max-file-size (" +
                                          std::to_string(max_size) + ")");
          return GST_FLOW_ERROR;
        }
        // Wait for the declared size when the header tells it (exact for fixed-size binary
        // elements); otherwise grow geometrically, which keeps re-parsing linear overall.
        st.next_attempt = r.min_bytes > avail ? r.min_bytes : 2 * avail;
        return GST_FLOW_OK;
      case ti::io::PlyStatus::kError:
        // After a file, bytes that start no other file are most likely the first file's own:
        // its header declared too few.
        if (st.files_out > 0 && r.error.rfind("not a PLY file", 0) == 0)
          r.error = std::to_string(avail) + " bytes follow the data the header declares (of file " +
                    std::to_string(st.files_out - 1) +
                    ") and do not start another PLY file (a wrong count?)";
        ti_ply_dec_post_error(self, r.error);
        return GST_FLOW_ERROR;
      case ti::io::PlyStatus::kComplete: {
        gst_adapter_flush(impl->adapter, r.consumed);
        st.next_attempt = 0;
        // A file that is exactly one input buffer (multifilesrc) lasts as long as it.
        const GstClockTime duration = distance == 0 && r.consumed == st.whole_buffer_size
                                          ? st.whole_buffer_duration
                                          : GST_CLOCK_TIME_NONE;
        st.whole_buffer_size = 0;
        const GstFlowReturn ret =
            ti_ply_dec_push(self, std::move(r.cloud), pts, duration, r.consumed);
        if (ret != GST_FLOW_OK)
          return ret;
        break;
      }
    }
  }
}

static GstFlowReturn ti_ply_dec_chain(GstPad* /*pad*/, GstObject* parent, GstBuffer* in) {
  TiPlyDec* self = TI_PLY_DEC(parent);
  Stream& st = self->impl->stream;
  const bool frame_per_buffer = st.settings.frame_per_buffer;
  if (GST_BUFFER_IS_DISCONT(in) && !frame_per_buffer &&
      gst_adapter_available(self->impl->adapter) > 0) {
    GST_WARNING_OBJECT(self, "discontinuity inside a file: dropping %zu buffered bytes",
                       gst_adapter_available(self->impl->adapter));
    ti_ply_dec_flush(self);
  }
  // In byte-stream mode the adapter owns the buffer from here on.
  if (!frame_per_buffer) {
    const bool starts_file = gst_adapter_available(self->impl->adapter) == 0;
    st.whole_buffer_size = starts_file ? gst_buffer_get_size(in) : 0;
    st.whole_buffer_duration = GST_BUFFER_DURATION(in);
    gst_adapter_push(self->impl->adapter, in);
  }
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
      } catch (const std::exception& e) {
        GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Unusable input caps: %s", e.what()), (nullptr));
        gst_event_unref(event);
        return FALSE;
      }
      gst_event_unref(event);
      st.caps_sent = false;
      return ti_ply_dec_ensure_caps(self);
    }
    case GST_EVENT_SEGMENT: {
      const GstSegment* segment;
      gst_event_parse_segment(event, &segment);
      if (segment->format == GST_FORMAT_TIME) {
        st.segment_sent = true;
        return gst_pad_event_default(pad, parent, event);
      }
      st.segment_seqnum = gst_event_get_seqnum(event);
      st.segment_sent = false;
      gst_event_unref(event);
      return TRUE;
    }
    case GST_EVENT_FLUSH_STOP:
      ti_ply_dec_flush(self);
      return gst_pad_event_default(pad, parent, event);
    case GST_EVENT_EOS:
      if (!st.settings.frame_per_buffer) {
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
    gst_adapter_clear(self->impl->adapter);
    self->impl->stream = Stream();
    const ti::gst::ObjectLock lock(self);
    self->impl->stream.settings = self->impl->settings;
    self->impl->stats = {};
  }
  const GstStateChangeReturn ret =
      GST_ELEMENT_CLASS(ti_ply_dec_parent_class)->change_state(element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_adapter_clear(self->impl->adapter);
  return ret;
}

static void ti_ply_dec_class_init(TiPlyDecClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiPlyDec, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiPlyDec, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiPlyDec, &ti_ply_dec_parent_class>;
  element_class->change_state = ti_ply_dec_change_state;

  properties.add(
      gobject_class,
      g_param_spec_boolean("frame-per-buffer", "Frame per buffer",
                           "Each input buffer must be one whole PLY file; false (the "
                           "default): the input is a byte stream of files cut anywhere (filesrc, "
                           "a socket, multifilesrc). Read when streaming starts",
                           kDefaultFramePerBuffer, ti::plugin::kReadyOnly),
      &Settings::frame_per_buffer);
  properties.add(
      gobject_class,
      g_param_spec_uint64("max-file-size", "Maximum file size",
                          "Byte-stream mode: the most bytes buffered for one file; a larger file "
                          "or a header declaring more is an error (0 = no limit). Read when "
                          "streaming starts",
                          0, G_MAXUINT64, kDefaultMaxFileSize, ti::plugin::kReadyOnly),
      &Settings::max_file_size);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Counters since the last READY->PAUSED: files, points, bytes-in",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& s = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-ply-dec-stats")
                                      .set("files", guint64(s.files))
                                      .set("points", guint64(s.points))
                                      .set("bytes-in", guint64(s.bytes_in))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kPlyTemplateCaps,
                               ti::gst::kCloudTemplateCaps);
  ti::plugin::set_metadata(element_class, "PLY point cloud decoder", "Codec/Decoder",
                           "Reads PLY files (ASCII or binary) into point clouds");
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
