/**
 * SECTION:element-ticlusterdemux
 * @title: ticlusterdemux
 *
 * Splits a camera cluster's stream into its four images as raw video.
 *
 * The input is `video/x-ti-cluster` (docs/media-types.md); the outputs are `src_ref`,
 * `src_second` and `src_third` (`video/x-raw,format=GRAY8`) and `src_colour`
 * (`video/x-raw,format=RGB`), with the stream's size and frame rate. Timestamps, flags and
 * layout-independent metadata (such as the studio's TiPoseMeta) are copied to every output.
 *
 * The outputs share the input's memory, without copying, wherever raw video allows it. Raw video
 * rows are 4-byte aligned by default, while the cluster stream's rows are tightly packed: for
 * an image whose rows are not a multiple of 4 bytes (a GRAY8 image 321 pixels wide), the output
 * still shares the memory and describes the tight rows with a GstVideoMeta when the downstream
 * element says (in the allocation query) that it reads GstVideoMeta; otherwise the rows are
 * copied into the default layout, as every raw video reader expects.
 *
 * An unlinked output does not stop the others (the flow returns are combined); the stream stops
 * when all outputs are unlinked or at the first error. As after any demuxer, give each branch a
 * `queue` when several sinks preroll in a non-live pipeline. A buffer that is not four memories of
 * the sizes the caps announce is an error naming the memory at fault.
 *
 * ## Example launch lines
 *
 * The studio's cluster 0: the colour camera on screen, the reference camera into PNG files:
 * |[
 * gst-launch-1.0 tistudiosrc num-buffers=30 ! ticlusterdemux name=d \
 *   d.src_colour ! queue ! videoconvert ! autovideosink \
 *   d.src_ref ! queue ! videoconvert ! pngenc ! multifilesink location=ref-%04d.png
 * ]|
 *
 * A real cluster's colour camera on screen (docs/cluster-capture.md):
 * |[
 * gst-launch-1.0 tidragonflysrc rig=rig.yaml cluster=0 ! ticlusterdemux name=d \
 *   d.src_colour ! queue ! videoconvert ! autovideosink
 * ]|
 *
 * See also: #ticlustermux, #tidragonflysrc, #tistudiosrc
 */
#include <gst/base/gstflowcombiner.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <array>
#include <atomic>
#include <exception>
#include <optional>
#include <span>
#include <string>

#include "capture/plane.h"
#include "core/error.h"
#include "element_class.h"
#include "elements.h"
#include "gst/buffer_views.h"
#include "gst/caps.h"
#include "gst/cluster_roles.h"
#include "gst/media_types.h"
#include "gst/meta_copy.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_demux_debug);
#define GST_CAT_DEFAULT ti_cluster_demux_debug

#define TI_TYPE_CLUSTER_DEMUX (ti_cluster_demux_get_type())
G_DECLARE_FINAL_TYPE(TiClusterDemux, ti_cluster_demux, TI, CLUSTER_DEMUX, GstElement)

namespace {

using ti::gst::bytes_per_pixel;
using ti::gst::kPadSuffix;
using ti::gst::kRoles;
using ti::gst::raw_format;
using ti::gst::raw_format_name;
using ti::gst::role_text;

struct Stats {
  guint64 frames = 0;
  guint64 copies = 0;  // output buffers repacked because downstream does not read GstVideoMeta
};

struct Output {
  GstVideoInfo info;          // the raw video layout (default strides)
  gsize row = 0;              // bytes of one tight row
  bool tight = false;         // the default stride is the tight row: share as is
  bool meta_checked = false;  // asked downstream whether it reads GstVideoMeta
  bool downstream_meta = false;
};

// From the caps event on; touched by the streaming thread (and reset with streaming stopped).
struct State {
  ti::gst::ClusterStreamInfo stream;
  std::array<Output, kRoles> outputs;
};

struct Impl {
  Stats stats;  // guarded by the object lock
  GstPad* sinkpad = nullptr;
  std::array<GstPad*, kRoles> srcpads{};
  GstFlowCombiner* combiner = nullptr;
  std::optional<State> state;
  // Set by a RECONFIGURE from downstream of an output: ask about GstVideoMeta again.
  std::array<std::atomic<bool>, kRoles> reconfigured{};
  // A muxer downstream sends the same seek through all four outputs: it goes upstream once.
  std::atomic<guint32> last_seek_seqnum{GST_SEQNUM_INVALID};
};

ti::plugin::PropertyTable<Impl> properties;

std::string src_name(int role) {
  return std::string("src_") + kPadSuffix[role];
}

}  // namespace

struct _TiClusterDemux {
  GstElement parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiClusterDemux, ti_cluster_demux, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE(ticlusterdemux, "ticlusterdemux", GST_RANK_NONE, TI_TYPE_CLUSTER_DEMUX)

static bool set_caps(TiClusterDemux* self, GstCaps* caps) {
  State st;
  try {
    st.stream = ti::gst::parse_cluster_caps(caps);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Unusable cluster caps: %s", e.what()),
                      ("%" GST_PTR_FORMAT, caps));
    return false;
  }
  for (int r = 0; r < kRoles; ++r) {
    Output& out = st.outputs[r];
    gst_video_info_set_format(&out.info, raw_format(r), st.stream.width, st.stream.height);
    GST_VIDEO_INFO_FPS_N(&out.info) = st.stream.framerate.num;
    GST_VIDEO_INFO_FPS_D(&out.info) = st.stream.framerate.den;
    out.row = gsize(bytes_per_pixel(r)) * st.stream.width;
    out.tight = GST_VIDEO_INFO_PLANE_STRIDE(&out.info, 0) == gint(out.row);
    g_autoptr(GstCaps) raw = gst_video_info_to_caps(&out.info);
    if (!gst_pad_push_event(self->impl->srcpads[r], gst_event_new_caps(raw)))
      GST_DEBUG_OBJECT(self->impl->srcpads[r], "caps refused downstream");
  }
  GST_DEBUG_OBJECT(self, "cluster %d, %dx%d", st.stream.cluster.id, st.stream.width,
                   st.stream.height);
  self->impl->state = std::move(st);
  return true;
}

static gboolean ti_cluster_demux_sink_event(GstPad* pad, GstObject* parent, GstEvent* event) {
  TiClusterDemux* self = TI_CLUSTER_DEMUX(parent);
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_STREAM_START: {
      // One stream per output, in the input's group.
      guint group = 0;
      const bool has_group = gst_event_parse_group_id(event, &group);
      if (!has_group)
        group = gst_util_group_id_next();
      GstStreamFlags flags = GST_STREAM_FLAG_NONE;
      gst_event_parse_stream_flags(event, &flags);
      for (int r = 0; r < kRoles; ++r) {
        GstPad* src = self->impl->srcpads[r];
        g_autofree char* id = gst_pad_create_stream_id(src, GST_ELEMENT(self), kPadSuffix[r]);
        GstEvent* start = gst_event_new_stream_start(id);
        gst_event_set_group_id(start, group);
        gst_event_set_stream_flags(start, flags);
        gst_pad_push_event(src, start);
      }
      gst_event_unref(event);
      return TRUE;
    }
    case GST_EVENT_CAPS: {
      GstCaps* caps = nullptr;
      gst_event_parse_caps(event, &caps);
      const bool ok = set_caps(self, caps);
      gst_event_unref(event);
      return ok;
    }
    case GST_EVENT_FLUSH_STOP:
      gst_flow_combiner_reset(self->impl->combiner);
      break;
    default:
      break;
  }
  return gst_pad_event_default(pad, parent, event);
}

// Asks downstream of output `role` whether it reads GstVideoMeta (once per caps).
static void check_downstream_meta(TiClusterDemux* self, int role, Output& out) {
  if (self->impl->reconfigured[role].exchange(false))
    out.meta_checked = false;
  if (out.meta_checked)
    return;
  out.meta_checked = true;
  g_autoptr(GstCaps) caps = gst_pad_get_current_caps(self->impl->srcpads[role]);
  if (!caps)
    return;
  GstQuery* query = gst_query_new_allocation(caps, FALSE);
  if (gst_pad_peer_query(self->impl->srcpads[role], query))
    out.downstream_meta = gst_query_find_allocation_meta(query, GST_VIDEO_META_API_TYPE, nullptr);
  gst_query_unref(query);
  GST_DEBUG_OBJECT(self->impl->srcpads[role], "downstream %s GstVideoMeta",
                   out.downstream_meta ? "reads" : "does not read");
}

static GstBuffer* output_buffer(TiClusterDemux* self, int role, Output& out, GstBuffer* in,
                                GstMemory* mem) {
  const int w = GST_VIDEO_INFO_WIDTH(&out.info), h = GST_VIDEO_INFO_HEIGHT(&out.info);
  GstBuffer* buf;
  if (!out.tight)
    check_downstream_meta(self, role, out);
  if (out.tight || out.downstream_meta) {
    buf = gst_buffer_new();
    gst_buffer_append_memory(buf, gst_memory_ref(mem));
    if (!out.tight) {
      gsize offset[GST_VIDEO_MAX_PLANES] = {0};
      gint stride[GST_VIDEO_MAX_PLANES] = {gint(out.row)};
      gst_buffer_add_video_meta_full(buf, GST_VIDEO_FRAME_FLAG_NONE, raw_format(role), w, h, 1,
                                     offset, stride);
    }
  } else {
    buf = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&out.info), nullptr);
    if (!buf)
      throw ti::core::Error("cannot allocate an output buffer");
    try {
      const ti::gst::ScopedMemoryMap src(mem, GST_MAP_READ);
      const ti::gst::ScopedMemoryMap dst(gst_buffer_peek_memory(buf, 0), GST_MAP_WRITE);
      if (!src.ok())
        throw ti::core::Error("cannot read memory " + std::to_string(role));
      if (!dst.ok())
        throw ti::core::Error("cannot write an output buffer");
      ti::capture::copy_plane(src.bytes(), out.row, dst.bytes(),
                              GST_VIDEO_INFO_PLANE_STRIDE(&out.info, 0), out.row, h);
    } catch (...) {
      gst_buffer_unref(buf);
      throw;
    }
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.copies++;
  }
  ti::gst::copy_frame_info(in, buf);
  return buf;
}

static GstFlowReturn ti_cluster_demux_chain(GstPad*, GstObject* parent, GstBuffer* in) {
  TiClusterDemux* self = TI_CLUSTER_DEMUX(parent);
  if (!self->impl->state) {
    gst_buffer_unref(in);
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("A cluster buffer before the caps"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  State& st = *self->impl->state;
  try {
    ti::gst::ClusterBufferView::check(in, st.stream.width, st.stream.height);
  } catch (const std::exception& e) {
    gst_buffer_unref(in);
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("%s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  GstFlowReturn combined = GST_FLOW_OK;
  for (int r = 0; r < kRoles; ++r) {
    GstPad* src = self->impl->srcpads[r];
    GstFlowReturn ret;
    if (!gst_pad_is_linked(src)) {
      ret = GST_FLOW_NOT_LINKED;
    } else {
      GstBuffer* out;
      try {
        out = output_buffer(self, r, st.outputs[r], in, gst_buffer_peek_memory(in, r));
      } catch (const std::exception& e) {
        gst_buffer_unref(in);
        GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot split the cluster buffer: %s", e.what()),
                          (nullptr));
        return GST_FLOW_ERROR;
      }
      ret = gst_pad_push(src, out);
    }
    combined = gst_flow_combiner_update_pad_flow(self->impl->combiner, src, ret);
    if (combined != GST_FLOW_OK && combined != GST_FLOW_NOT_LINKED)
      break;
  }
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.frames++;
  }
  gst_buffer_unref(in);
  return combined;
}

static gboolean ti_cluster_demux_src_event(GstPad* pad, GstObject* parent, GstEvent* event) {
  TiClusterDemux* self = TI_CLUSTER_DEMUX(parent);
  if (GST_EVENT_TYPE(event) == GST_EVENT_SEEK) {
    const guint32 seqnum = gst_event_get_seqnum(event);
    if (self->impl->last_seek_seqnum.exchange(seqnum) == seqnum) {
      GST_DEBUG_OBJECT(pad, "seek %u already sent upstream", seqnum);
      gst_event_unref(event);
      return TRUE;
    }
  }
  if (GST_EVENT_TYPE(event) == GST_EVENT_RECONFIGURE) {
    // A new downstream may read GstVideoMeta differently: ask again before the next buffer.
    for (int r = 0; r < kRoles; ++r)
      if (self->impl->srcpads[r] == pad)
        self->impl->reconfigured[r] = true;
  }
  return gst_pad_event_default(pad, parent, event);
}

static GstStateChangeReturn ti_cluster_demux_change_state(GstElement* element,
                                                          GstStateChange transition) {
  TiClusterDemux* self = TI_CLUSTER_DEMUX(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    gst_flow_combiner_reset(self->impl->combiner);
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = {};
  }
  const GstStateChangeReturn ret =
      GST_ELEMENT_CLASS(ti_cluster_demux_parent_class)->change_state(element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    self->impl->state.reset();
    gst_flow_combiner_reset(self->impl->combiner);
  }
  return ret;
}

static void ti_cluster_demux_finalize(GObject* object) {
  TiClusterDemux* self = TI_CLUSTER_DEMUX(object);
  gst_flow_combiner_free(self->impl->combiner);
  delete self->impl;
  G_OBJECT_CLASS(ti_cluster_demux_parent_class)->finalize(object);
}

static void ti_cluster_demux_class_init(TiClusterDemuxClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->get_property = ti::plugin::get_table_property<TiClusterDemux, properties>;
  gobject_class->finalize = ti_cluster_demux_finalize;
  element_class->change_state = ti_cluster_demux_change_state;

  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last start: frames split, and copies (output buffers whose "
                         "rows were repacked because downstream does not read GstVideoMeta)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-cluster-demux-stats")
                                      .set("frames", guint64(impl.stats.frames))
                                      .set("copies", guint64(impl.stats.copies))
                                      .take());
      });

  g_autoptr(GstCaps) sink_caps = gst_caps_from_string(ti::gst::kClusterTemplateCaps);
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new("sink", GST_PAD_SINK, GST_PAD_ALWAYS, sink_caps));
  for (int r = 0; r < kRoles; ++r) {
    g_autofree char* caps_text = g_strdup_printf(
        "video/x-raw, format=(string)%s, width=(int)[1, 65535], height=(int)[1, 65535], "
        "framerate=(fraction)[0/1, 2147483647/1]",
        raw_format_name(r));
    g_autoptr(GstCaps) caps = gst_caps_from_string(caps_text);
    gst_element_class_add_pad_template(
        element_class,
        gst_pad_template_new(src_name(r).c_str(), GST_PAD_SRC, GST_PAD_ALWAYS, caps));
  }
  ti::plugin::set_metadata(
      element_class, "Camera cluster demuxer", "Codec/Demuxer/Video",
      "Splits a video/x-ti-cluster stream into the raw video of its three monochrome and its "
      "colour camera");
  GST_DEBUG_CATEGORY_INIT(ti_cluster_demux_debug, "ticlusterdemux", 0, "Camera cluster demuxer");
}

static void ti_cluster_demux_init(TiClusterDemux* self) {
  self->impl = new Impl();
  GstElementClass* klass = GST_ELEMENT_GET_CLASS(self);
  self->impl->combiner = gst_flow_combiner_new();
  GstPad* sink =
      gst_pad_new_from_template(gst_element_class_get_pad_template(klass, "sink"), "sink");
  gst_pad_set_event_function(sink, ti_cluster_demux_sink_event);
  gst_pad_set_chain_function(sink, ti_cluster_demux_chain);
  self->impl->sinkpad = sink;
  gst_element_add_pad(GST_ELEMENT(self), sink);
  for (int r = 0; r < kRoles; ++r) {
    const std::string name = src_name(r);
    GstPad* src = gst_pad_new_from_template(gst_element_class_get_pad_template(klass, name.c_str()),
                                            name.c_str());
    gst_pad_use_fixed_caps(src);
    gst_pad_set_event_function(src, ti_cluster_demux_src_event);
    self->impl->srcpads[r] = src;
    gst_element_add_pad(GST_ELEMENT(self), src);
    gst_flow_combiner_add_pad(self->impl->combiner, src);
  }
}
