/**
 * SECTION:element-tirgbdenc
 * @title: tirgbdenc
 *
 * Lossless coding of one cluster's depth and colour for the link to the fusion machine.
 *
 * The input is `video/x-ti-rgbd`, the output `video/x-ti-rgbd-rlez`, as the original system sent
 * it: run lengths of the pixels with and without depth, predicted depth and colour, zlib
 * (lib/codec/rgbd_rlez.h; the payload byte by byte: docs/rgbd-rlez.md). Titrinocular's output
 * shrinks about 15 times; the studio's ground truth, whose no-depth pixels keep the room's
 * colour, about 3.6 times.
 *
 * Every buffer is a key frame (no state between frames): the decoder can start anywhere and a
 * lost buffer costs one frame. Caps fields (size, frame rate, cluster, calibration), timestamps,
 * flags and metas without tags (the studio's true pose, for instance) go through.
 * #tirgbdenc:stats counts bytes and time; the element logs the compression ratio at EOS
 * (`GST_DEBUG=tirgbdenc:4`).
 *
 * ## Example launch lines
 *
 * Titrinocular's depth of the studio coded and decoded, on screen:
 * |[
 * gst-launch-1.0 tistudiosrc empty-frames=10 num-buffers=40 ! titrinocular ! tirgbdenc ! \
 *     tirgbddec ! tirgbdview ! videoconvert ! autovideosink
 * ]|
 *
 * A cluster machine sending cluster 3 to the fusion machine over RTP (the receiver: #tirgbddec):
 * |[
 * gst-launch-1.0 tistudiosrc cluster=3 empty-frames=10 is-live=true ! titrinocular ! \
 *     tirgbdenc ! rtpgstpay config-interval=1 ! udpsink host=fusion.local port=5003
 * ]|
 *
 * See also: #tirgbddec, #rtpgstpay, #titrinocular, #tifuse
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <exception>
#include <optional>
#include <vector>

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
#include "ti-enums.h"
#include "ticodecenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_rgbd_enc_debug);
#define GST_CAT_DEFAULT ti_rgbd_enc_debug

#define TI_TYPE_RGBD_ENC (ti_rgbd_enc_get_type())
G_DECLARE_FINAL_TYPE(TiRgbdEnc, ti_rgbd_enc, TI, RGBD_ENC, GstBaseTransform)

namespace {

const ti::codec::RgbdRlezOptions kDefaults{};
constexpr TiRlezStrategy kDefaultStrategy = TI_RLEZ_STRATEGY_RLE;

struct Settings {
  int level = kDefaults.level;
  TiRlezStrategy strategy = kDefaultStrategy;
};

struct Stats {
  guint64 frames = 0, bytes_in = 0, bytes_out = 0;
  double encode_ms = 0;  // total
};

struct State {
  explicit State(const ti::codec::RgbdRlezOptions& options) : encoder(options) {}
  ti::gst::ClusterStreamInfo info;
  bool negotiated = false;
  ti::codec::RgbdRlezEncoder encoder;
  std::vector<std::uint8_t> payload;  // reused between frames
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  // Touched only with streaming stopped (start, stop) or from the streaming thread.
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;

ti::codec::RgbdRlezOptions to_options(const Settings& s) {
  ti::codec::RgbdRlezOptions o;
  o.level = s.level;
  o.strategy = s.strategy == TI_RLEZ_STRATEGY_LZ77 ? ti::codec::RlezStrategy::kLz77
                                                   : ti::codec::RlezStrategy::kRle;
  return o;
}

double ratio(const Stats& s) {
  return s.bytes_out ? double(s.bytes_in) / double(s.bytes_out) : 0.0;
}

}  // namespace

struct _TiRgbdEnc {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRgbdEnc, ti_rgbd_enc, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tirgbdenc, "tirgbdenc", GST_RANK_NONE, TI_TYPE_RGBD_ENC)

static gboolean ti_rgbd_enc_start(GstBaseTransform* trans) {
  TiRgbdEnc* self = TI_RGBD_ENC(trans);
  GST_OBJECT_LOCK(self);
  const Settings s = self->impl->settings;
  self->impl->stats = {};
  GST_OBJECT_UNLOCK(self);
  self->impl->state.emplace(to_options(s));
  return TRUE;
}

static void log_summary(TiRgbdEnc* self) {
  const Stats s = ti::gst::locked_copy(self, self->impl->stats);
  GST_INFO_OBJECT(self,
                  "%" G_GUINT64_FORMAT " frames, %" G_GUINT64_FORMAT " -> %" G_GUINT64_FORMAT
                  " bytes (ratio %.2f), %.3f ms per frame",
                  s.frames, s.bytes_in, s.bytes_out, ratio(s),
                  s.frames ? s.encode_ms / double(s.frames) : 0.0);
}

static gboolean ti_rgbd_enc_stop(GstBaseTransform* trans) {
  TI_RGBD_ENC(trans)->impl->state.reset();
  return TRUE;
}

static gboolean ti_rgbd_enc_sink_event(GstBaseTransform* trans, GstEvent* event) {
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS)
    log_summary(TI_RGBD_ENC(trans));
  return GST_BASE_TRANSFORM_CLASS(ti_rgbd_enc_parent_class)->sink_event(trans, event);
}

static gboolean ti_rgbd_enc_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps*) {
  TiRgbdEnc* self = TI_RGBD_ENC(trans);
  if (!self->impl->state)
    ti_rgbd_enc_start(trans);
  State& st = *self->impl->state;
  try {
    st.info = ti::gst::parse_cluster_caps(incaps);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Bad rgbd caps: %s", e.what()), (nullptr));
    st.negotiated = false;
    return FALSE;
  }
  st.negotiated = true;
  GST_INFO_OBJECT(self, "cluster %d, %dx%d", st.info.cluster.id, st.info.width, st.info.height);
  return TRUE;
}

static GstFlowReturn ti_rgbd_enc_prepare_output_buffer(GstBaseTransform* trans, GstBuffer* input,
                                                       GstBuffer** outbuf) {
  TiRgbdEnc* self = TI_RGBD_ENC(trans);
  if (!self->impl->state || !self->impl->state->negotiated) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  // The payload memory is appended by transform(), once its size is known.
  *outbuf = gst_buffer_new();
  ti::gst::copy_frame_info(input, *outbuf);
  GST_BUFFER_FLAG_UNSET(*outbuf, GST_BUFFER_FLAG_DELTA_UNIT);  // every frame is a key frame
  return GST_FLOW_OK;
}

static GstFlowReturn ti_rgbd_enc_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                           GstBuffer* outbuf) {
  TiRgbdEnc* self = TI_RGBD_ENC(trans);
  State& st = *self->impl->state;
  const int w = st.info.width, h = st.info.height;
  const gsize pixels = gsize(w) * h;
  std::optional<ti::gst::RgbdBufferView> view;
  try {
    view.emplace(inbuf, w, h);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("%s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  const ti::codec::RgbdRlezOptions options =
      ti::gst::with_lock(self, [&] { return to_options(self->impl->settings); });
  const double t0 = ti::core::thread_cpu_ms();
  try {
    const ti::codec::RgbdRlezOptions& current = st.encoder.options();
    if (options.level != current.level || options.strategy != current.strategy)
      st.encoder.set_options(options);
    st.encoder.encode(view->frame(), st.payload);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, ENCODE, ("Cannot encode the rgbd frame: %s", e.what()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  const double ms = ti::core::thread_cpu_ms() - t0;
  const gsize size = st.payload.size();
  void* data = g_memdup2(st.payload.data(), size);
  gst_buffer_append_memory(
      outbuf, gst_memory_new_wrapped(GstMemoryFlags(0), data, size, 0, size, data, g_free));
  GST_OBJECT_LOCK(self);
  Stats& s = self->impl->stats;
  s.frames++;
  s.bytes_in += 5 * pixels;
  s.bytes_out += size;
  s.encode_ms += ms;
  GST_OBJECT_UNLOCK(self);
  GST_LOG_OBJECT(self,
                 "frame %" GST_TIME_FORMAT ": %" G_GSIZE_FORMAT " bytes (ratio %.2f), %.3f ms",
                 GST_TIME_ARGS(GST_BUFFER_PTS(inbuf)), size, double(5 * pixels) / double(size), ms);
  return GST_FLOW_OK;
}

static void ti_rgbd_enc_class_init(TiRgbdEncClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRgbdEnc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRgbdEnc, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRgbdEnc, &ti_rgbd_enc_parent_class>;
  trans_class->start = ti_rgbd_enc_start;
  trans_class->stop = ti_rgbd_enc_stop;
  trans_class->sink_event = ti_rgbd_enc_sink_event;
  trans_class->transform_caps =
      ti::plugin::transform_media_type<ti::gst::kRgbdMediaType, ti::gst::kRgbdRlezMediaType>;
  trans_class->set_caps = ti_rgbd_enc_set_caps;
  trans_class->prepare_output_buffer = ti_rgbd_enc_prepare_output_buffer;
  trans_class->transform = ti_rgbd_enc_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto playing = ti::plugin::kPlaying;
  properties.add(
      gobject_class,
      g_param_spec_int("compression-level", "Compression level",
                       "zlib level: 0 stores the body uncompressed; with strategy=lz77, 1 (fast) "
                       "to 9 (small, slow); strategy=rle codes the same at any level above 0",
                       0, 9, kDefaults.level, playing),
      &Settings::level);
  properties.add(
      gobject_class,
      g_param_spec_enum("strategy", "Strategy",
                        "rle: zlib looks for repeats of the previous byte only (the fastest, and "
                        "on depth maps and camera colour also the smallest); lz77: zlib's full "
                        "string matching at compression-level (slower; on the studio's frames "
                        "no smaller)",
                        TI_TYPE_RLEZ_STRATEGY, kDefaultStrategy, playing),
      &Settings::strategy);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames, bytes-in (5 bytes per pixel), "
                         "bytes-out, ratio (bytes-in / bytes-out), mean-ms (CPU time of the "
                         "streaming thread per frame)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        g_value_take_boxed(
            value, ti::gst::StructureBuilder("application/x-ti-rgbd-enc-stats")
                       .set("frames", guint64(st.frames))
                       .set("bytes-in", guint64(st.bytes_in))
                       .set("bytes-out", guint64(st.bytes_out))
                       .set("ratio", double(ratio(st)))
                       .set("mean-ms", double(st.frames ? st.encode_ms / double(st.frames) : 0.0))
                       .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kRgbdTemplateCaps,
                               ti::gst::kRgbdRlezTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "RGBD RLE + zlib encoder", "Codec/Encoder/Video",
      "Lossless coding of a cluster's depth and colour: run lengths, prediction, zlib");
  gst_type_mark_as_plugin_api(TI_TYPE_RLEZ_STRATEGY, (GstPluginAPIFlags)0);
  GST_DEBUG_CATEGORY_INIT(ti_rgbd_enc_debug, "tirgbdenc", 0, "RGBD RLE + zlib encoder");
}

static void ti_rgbd_enc_init(TiRgbdEnc* self) {
  self->impl = new Impl();
}
