/**
 * SECTION:element-tiplyenc
 * @title: tiplyenc
 *
 * Writes each point cloud (application/x-ti-cloud) as one PLY file (application/x-ply).
 *
 * The file holds float x, y, z, uchar red, green, blue and, when the cloud has cluster indices
 * and #tiplyenc:write-cluster is set, uchar cluster (docs/ply.md). ASCII output reads back to the
 * same floats.
 *
 * ## Example launch line
 *
 * A sequence of PLY files of any dialect converted to ASCII PLY:
 * |[
 * gst-launch-1.0 multifilesrc location=in%05d.ply caps=application/x-ply ! tiplydec ! \
 *     tiplyenc format=ascii ! multifilesink location=out%05d.ply
 * ]|
 *
 * See also: #tiplydec, #tifuse, #multifilesink
 */
#include <gst/gst.h>

#include <exception>
#include <vector>

#include "core/error.h"
#include "element_class.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/structure_builder.h"
#include "io/ply.h"
#include "param_flags.h"
#include "property_table.h"
#include "ti-enums.h"
#include "tiplyformat.h"

GST_DEBUG_CATEGORY_STATIC(ti_ply_enc_debug);
#define GST_CAT_DEFAULT ti_ply_enc_debug

#define TI_TYPE_PLY_ENC (ti_ply_enc_get_type())
G_DECLARE_FINAL_TYPE(TiPlyEnc, ti_ply_enc, TI, PLY_ENC, GstElement)

namespace {

constexpr TiPlyFormat kDefaultFormat = TI_PLY_FORMAT_BINARY_LITTLE_ENDIAN;
constexpr gboolean kDefaultWriteCluster = TRUE;

struct Settings {
  TiPlyFormat format = kDefaultFormat;
  bool write_cluster = kDefaultWriteCluster;
};

struct Stats {
  guint64 frames = 0, points = 0, bytes_out = 0;
};

// Everything with a constructor lives here, not in the GObject struct.
struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
};

ti::plugin::PropertyTable<Impl> properties;

ti::io::PlyFormat to_core(TiPlyFormat f) {
  switch (f) {
    case TI_PLY_FORMAT_ASCII:
      return ti::io::PlyFormat::kAscii;
    case TI_PLY_FORMAT_BINARY_BIG_ENDIAN:
      return ti::io::PlyFormat::kBinaryBigEndian;
    case TI_PLY_FORMAT_BINARY_LITTLE_ENDIAN:
    default:
      return ti::io::PlyFormat::kBinaryLittleEndian;
  }
}

}  // namespace

struct _TiPlyEnc {
  GstElement parent;
  GstPad* sinkpad;
  GstPad* srcpad;
  Impl* impl;
};

G_DEFINE_TYPE(TiPlyEnc, ti_ply_enc, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE(tiplyenc, "tiplyenc", GST_RANK_NONE, TI_TYPE_PLY_ENC)

static gboolean ti_ply_enc_sink_event(GstPad* pad, GstObject* parent, GstEvent* event) {
  TiPlyEnc* self = TI_PLY_ENC(parent);
  if (GST_EVENT_TYPE(event) != GST_EVENT_CAPS)
    return gst_pad_event_default(pad, parent, event);
  GstCaps* caps = nullptr;
  gst_event_parse_caps(event, &caps);
  ti::gst::Framerate fps;
  try {
    fps = ti::gst::parse_framerate(caps);
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Unusable input caps: %s", e.what()), (nullptr));
    gst_event_unref(event);
    return FALSE;
  }
  gst_event_unref(event);
  g_autoptr(GstCaps) out = gst_caps_new_empty_simple(ti::gst::kPlyMediaType);
  if (fps.num > 0)
    gst_caps_set_simple(out, "framerate", GST_TYPE_FRACTION, fps.num, fps.den, nullptr);
  return gst_pad_push_event(self->srcpad, gst_event_new_caps(out));
}

static void free_bytes(gpointer data) {
  delete static_cast<std::vector<std::uint8_t>*>(data);
}

static GstFlowReturn ti_ply_enc_chain(GstPad* /*pad*/, GstObject* parent, GstBuffer* in) {
  TiPlyEnc* self = TI_PLY_ENC(parent);
  Settings settings;
  {
    const ti::gst::ObjectLock lock(self);
    settings = self->impl->settings;
  }

  GstBuffer* out = nullptr;
  std::size_t points = 0;
  try {
    ti::io::PlyWriteOptions opts;
    opts.format = to_core(settings.format);
    opts.write_cluster = settings.write_cluster;
    opts.comment = "teleimmersion tiplyenc";
    std::vector<std::uint8_t>* bytes;
    {
      ti::gst::MappedCloud cloud(in);
      points = cloud.view().count;
      bytes = new std::vector<std::uint8_t>(ti::io::write_ply(cloud.view().to_cloud(), opts));
    }
    out = gst_buffer_new_wrapped_full(GST_MEMORY_FLAG_READONLY, bytes->data(), bytes->size(), 0,
                                      bytes->size(), bytes, free_bytes);
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Invalid point cloud buffer: %s", e.what()),
                      (nullptr));
    gst_buffer_unref(in);
    return GST_FLOW_ERROR;
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Cannot write PLY: %s", e.what()), (nullptr));
    gst_buffer_unref(in);
    return GST_FLOW_ERROR;
  }
  gst_buffer_copy_into(
      out, in, (GstBufferCopyFlags)(GST_BUFFER_COPY_FLAGS | GST_BUFFER_COPY_TIMESTAMPS), 0, -1);
  gst_buffer_unref(in);

  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.frames++;
    self->impl->stats.points += points;
    self->impl->stats.bytes_out += gst_buffer_get_size(out);
  }
  GST_LOG_OBJECT(self, "%zu points -> %zu PLY bytes", points, gst_buffer_get_size(out));
  return gst_pad_push(self->srcpad, out);
}

static GstStateChangeReturn ti_ply_enc_change_state(GstElement* element,
                                                    GstStateChange transition) {
  TiPlyEnc* self = TI_PLY_ENC(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = {};
  }
  return GST_ELEMENT_CLASS(ti_ply_enc_parent_class)->change_state(element, transition);
}

static void ti_ply_enc_class_init(TiPlyEncClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiPlyEnc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiPlyEnc, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiPlyEnc, &ti_ply_enc_parent_class>;
  element_class->change_state = ti_ply_enc_change_state;

  properties.add(
      gobject_class,
      g_param_spec_enum("format", "Format",
                        "PLY encoding: ascii (text), binary-little-endian or binary-big-endian",
                        TI_TYPE_PLY_FORMAT, kDefaultFormat, ti::plugin::kPlaying),
      &Settings::format);
  properties.add(
      gobject_class,
      g_param_spec_boolean("write-cluster", "Write cluster",
                           "Write each point's camera-cluster index as 'property uchar cluster' "
                           "when the cloud carries one",
                           kDefaultWriteCluster, ti::plugin::kPlaying),
      &Settings::write_cluster);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Counters since the last READY->PAUSED: frames, points, bytes-out",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& s = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-ply-enc-stats")
                                      .set("frames", guint64(s.frames))
                                      .set("points", guint64(s.points))
                                      .set("bytes-out", guint64(s.bytes_out))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kCloudTemplateCaps,
                               ti::gst::kPlyTemplateCaps);
  ti::plugin::set_metadata(element_class, "PLY point cloud encoder", "Codec/Encoder",
                           "Writes each point cloud as a PLY file (ASCII or binary)");
  gst_type_mark_as_plugin_api(TI_TYPE_PLY_FORMAT, (GstPluginAPIFlags)0);
  GST_DEBUG_CATEGORY_INIT(ti_ply_enc_debug, "tiplyenc", 0, "PLY point cloud encoder");
}

static void ti_ply_enc_init(TiPlyEnc* self) {
  self->impl = new Impl();
  GstElementClass* klass = GST_ELEMENT_GET_CLASS(self);
  self->sinkpad =
      gst_pad_new_from_template(gst_element_class_get_pad_template(klass, "sink"), "sink");
  gst_pad_set_chain_function(self->sinkpad, ti_ply_enc_chain);
  gst_pad_set_event_function(self->sinkpad, ti_ply_enc_sink_event);
  gst_element_add_pad(GST_ELEMENT(self), self->sinkpad);
  self->srcpad = gst_pad_new_from_template(gst_element_class_get_pad_template(klass, "src"), "src");
  gst_pad_use_fixed_caps(self->srcpad);
  gst_element_add_pad(GST_ELEMENT(self), self->srcpad);
}
