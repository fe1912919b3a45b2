/**
 * SECTION:element-tirgbddec
 * @title: tirgbddec
 *
 * Decodes a cluster's losslessly coded depth and colour, bit for bit.
 *
 * The input is `video/x-ti-rgbd-rlez` (from #tirgbdenc; payload: docs/rgbd-rlez.md), the output
 * `video/x-ti-rgbd`: depth in millimetres and registered colour of one cluster, with the caps
 * fields (size, frame rate, cluster, calibration), timestamps, flags and metas without tags of
 * the input. Every buffer is decoded on its own.
 *
 * A payload that is truncated, corrupt, of another frame size than the caps or whose header
 * lies is a stream error (`GST_STREAM_ERROR_DECODE`) naming the problem, for example
 * `Cannot decode rgbd-rlez frame 3: rgbd-rlez: the payload holds a 640x480 frame, the stream is
 * 320x240`; the decoder never reads outside the payload and allocates no more than the
 * caps' frame size allows. #tirgbddec:stats counts frames, bytes and time.
 *
 * ## Example launch lines
 *
 * The studio's true depth coded and decoded, on screen:
 * |[
 * gst-launch-1.0 tistudiosrc output=rgbd num-buffers=30 ! tirgbdenc ! tirgbddec ! \
 *     tirgbdview ! videoconvert ! autovideosink
 * ]|
 *
 * The fusion machine's end of a cluster link over RTP (the sender: #tirgbdenc):
 * |[
 * gst-launch-1.0 udpsrc port=5003 \
 *     caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-GST" ! \
 *     rtpgstdepay ! tirgbddec ! tirgbdview ! videoconvert ! autovideosink
 * ]|
 *
 * See also: #tirgbdenc, #rtpgstdepay, #tirgbdview, #tifuse
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <exception>
#include <optional>

#include "codec/rgbd_rlez.h"
#include "core/cpu_time.h"
#include "element_class.h"
#include "elements.h"
#include "gst/buffer_views.h"
#include "gst/caps.h"
#include "gst/media_types.h"
#include "gst/meta_copy.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_rgbd_dec_debug);
#define GST_CAT_DEFAULT ti_rgbd_dec_debug

#define TI_TYPE_RGBD_DEC (ti_rgbd_dec_get_type())
G_DECLARE_FINAL_TYPE(TiRgbdDec, ti_rgbd_dec, TI, RGBD_DEC, GstBaseTransform)

namespace {

// 4096 x 4096: far beyond any cluster camera, far below what a lying stream could make the
// decoder allocate (65535 x 65535 x 5 bytes, 21 GB).
constexpr guint64 kDefaultMaxPixels = guint64(4096) * 4096;

struct Stats {
  guint64 frames = 0, bytes_in = 0, bytes_out = 0;
  double decode_ms = 0;  // total
};

struct State {
  ti::gst::ClusterStreamInfo info;
  bool negotiated = false;
  guint64 frame = 0;  // frames seen, for messages
  ti::codec::RgbdRlezDecoder decoder;
};

struct Settings {
  guint64 max_pixels = kDefaultMaxPixels;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  // Touched only with streaming stopped (start, stop) or from the streaming thread.
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiRgbdDec {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRgbdDec, ti_rgbd_dec, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tirgbddec, "tirgbddec", GST_RANK_NONE, TI_TYPE_RGBD_DEC)

static gboolean ti_rgbd_dec_start(GstBaseTransform* trans) {
  TiRgbdDec* self = TI_RGBD_DEC(trans);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = {};
  }
  self->impl->state.emplace();
  return TRUE;
}

static gboolean ti_rgbd_dec_stop(GstBaseTransform* trans) {
  TI_RGBD_DEC(trans)->impl->state.reset();
  return TRUE;
}

static gboolean ti_rgbd_dec_sink_event(GstBaseTransform* trans, GstEvent* event) {
  TiRgbdDec* self = TI_RGBD_DEC(trans);
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
    const Stats s = ti::gst::locked_copy(self, self->impl->stats);
    GST_INFO_OBJECT(self,
                    "%" G_GUINT64_FORMAT " frames, %" G_GUINT64_FORMAT " -> %" G_GUINT64_FORMAT
                    " bytes, %.3f ms per frame",
                    s.frames, s.bytes_in, s.bytes_out,
                    s.frames ? s.decode_ms / double(s.frames) : 0.0);
  }
  return GST_BASE_TRANSFORM_CLASS(ti_rgbd_dec_parent_class)->sink_event(trans, event);
}

static gboolean ti_rgbd_dec_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps*) {
  TiRgbdDec* self = TI_RGBD_DEC(trans);
  if (!self->impl->state)
    self->impl->state.emplace();
  State& st = *self->impl->state;
  try {
    st.info = ti::gst::parse_cluster_caps(incaps);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Bad rgbd-rlez caps: %s", e.what()), (nullptr));
    st.negotiated = false;
    return FALSE;
  }
  const guint64 max_pixels = ti::gst::locked_copy(self, self->impl->settings.max_pixels);
  const guint64 pixels = guint64(st.info.width) * guint64(st.info.height);
  if (max_pixels > 0 && pixels > max_pixels) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("Bad rgbd-rlez caps: %dx%d is %" G_GUINT64_FORMAT
                       " pixels, more than max-pixels (%" G_GUINT64_FORMAT ")",
                       st.info.width, st.info.height, pixels, max_pixels),
                      (nullptr));
    st.negotiated = false;
    return FALSE;
  }
  st.negotiated = true;
  GST_INFO_OBJECT(self, "cluster %d, %dx%d", st.info.cluster.id, st.info.width, st.info.height);
  return TRUE;
}

static GstFlowReturn ti_rgbd_dec_prepare_output_buffer(GstBaseTransform* trans, GstBuffer* input,
                                                       GstBuffer** outbuf) {
  TiRgbdDec* self = TI_RGBD_DEC(trans);
  if (!self->impl->state || !self->impl->state->negotiated) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const State& st = *self->impl->state;
  const gsize pixels = gsize(st.info.width) * st.info.height;
  GstMemory* depth = gst_allocator_alloc(nullptr, 2 * pixels, nullptr);
  GstMemory* colour = gst_allocator_alloc(nullptr, 3 * pixels, nullptr);
  if (!depth || !colour) {
    if (depth)
      gst_memory_unref(depth);
    if (colour)
      gst_memory_unref(colour);
    GST_ELEMENT_ERROR(self, RESOURCE, NO_SPACE_LEFT,
                      ("Cannot allocate a %dx%d frame", st.info.width, st.info.height), (nullptr));
    return GST_FLOW_ERROR;
  }
  *outbuf = gst_buffer_new();
  gst_buffer_append_memory(*outbuf, depth);
  gst_buffer_append_memory(*outbuf, colour);
  ti::gst::copy_frame_info(input, *outbuf);
  GST_BUFFER_FLAG_UNSET(*outbuf, GST_BUFFER_FLAG_DELTA_UNIT);
  return GST_FLOW_OK;
}

static GstFlowReturn ti_rgbd_dec_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                           GstBuffer* outbuf) {
  TiRgbdDec* self = TI_RGBD_DEC(trans);
  State& st = *self->impl->state;
  const int w = st.info.width, h = st.info.height;
  const guint64 frame_number = st.frame++;
  const ti::gst::ScopedBufferMap in(inbuf);
  std::optional<ti::gst::RgbdBufferView> out;
  if (!ti::gst::map_rgbd_output(GST_ELEMENT(self), outbuf, w, h, out))
    return GST_FLOW_ERROR;
  if (!in.ok()) {
    GST_ELEMENT_ERROR(self, CORE, FAILED, ("Cannot map the input buffer"), (nullptr));
    return GST_FLOW_ERROR;
  }
  const double t0 = ti::core::thread_cpu_ms();
  try {
    st.decoder.decode(in.bytes(), w, h, out->frame());
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(
        self, STREAM, DECODE,
        ("Cannot decode rgbd-rlez frame %" G_GUINT64_FORMAT ": %s", frame_number, e.what()),
        ("%" G_GSIZE_FORMAT " bytes at %" GST_TIME_FORMAT ", caps %dx%d", in.bytes().size(),
         GST_TIME_ARGS(GST_BUFFER_PTS(inbuf)), w, h));
    return GST_FLOW_ERROR;
  }
  const double ms = ti::core::thread_cpu_ms() - t0;
  GST_OBJECT_LOCK(self);
  Stats& s = self->impl->stats;
  s.frames++;
  s.bytes_in += in.bytes().size();
  s.bytes_out += 5 * gsize(w) * h;
  s.decode_ms += ms;
  GST_OBJECT_UNLOCK(self);
  GST_LOG_OBJECT(self, "frame %" GST_TIME_FORMAT ": %" G_GSIZE_FORMAT " bytes, %.3f ms",
                 GST_TIME_ARGS(GST_BUFFER_PTS(inbuf)), in.bytes().size(), ms);
  return GST_FLOW_OK;
}

static void ti_rgbd_dec_class_init(TiRgbdDecClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRgbdDec, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRgbdDec, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRgbdDec, &ti_rgbd_dec_parent_class>;
  trans_class->start = ti_rgbd_dec_start;
  trans_class->stop = ti_rgbd_dec_stop;
  trans_class->sink_event = ti_rgbd_dec_sink_event;
  trans_class->transform_caps =
      ti::plugin::transform_media_type<ti::gst::kRgbdRlezMediaType, ti::gst::kRgbdMediaType>;
  trans_class->set_caps = ti_rgbd_dec_set_caps;
  trans_class->prepare_output_buffer = ti_rgbd_dec_prepare_output_buffer;
  trans_class->transform = ti_rgbd_dec_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  properties.add(
      gobject_class,
      g_param_spec_uint64("max-pixels", "Maximum pixels",
                          "Largest frame (width x height) the caps may announce; larger caps are "
                          "refused before anything is allocated. 0 = no limit",
                          0, G_MAXUINT64, kDefaultMaxPixels, ti::plugin::kReadyOnly),
      &Settings::max_pixels);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames, bytes-in, bytes-out (5 bytes per "
                         "pixel), mean-ms (CPU time of the streaming thread per frame)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        g_value_take_boxed(
            value, ti::gst::StructureBuilder("application/x-ti-rgbd-dec-stats")
                       .set("frames", guint64(st.frames))
                       .set("bytes-in", guint64(st.bytes_in))
                       .set("bytes-out", guint64(st.bytes_out))
                       .set("mean-ms", double(st.frames ? st.decode_ms / double(st.frames) : 0.0))
                       .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kRgbdRlezTemplateCaps,
                               ti::gst::kRgbdTemplateCaps);
  ti::plugin::set_metadata(element_class, "RGBD RLE + zlib decoder", "Codec/Decoder/Video",
                           "Decodes a cluster's losslessly coded depth and colour");
  GST_DEBUG_CATEGORY_INIT(ti_rgbd_dec_debug, "tirgbddec", 0, "RGBD RLE + zlib decoder");
}

static void ti_rgbd_dec_init(TiRgbdDec* self) {
  self->impl = new Impl();
}
