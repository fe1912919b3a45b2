/**
 * SECTION:element-ticlusterlinksrc
 * @title: ticlusterlinksrc
 *
 * The fusion machine's end of one cluster link: listens on a TCP port for a cluster sender's
 * GDP stream (`tirgbdenc ! gdppay ! tcpclientsink` on the cluster computer) and gives its
 * buffers and events, and listens again when the sender leaves, so that a sender that died and
 * was started again is taken back.
 *
 * A bin of `tcpserversrc` and `gdpdepay`. When the sender's connection closes, its stream ends
 * (EOS: #tifuse goes on without the cluster); the element then listens on the same port again.
 * The next sender's stream is preceded by a flush, so that the elements downstream (a queue,
 * #tirgbddec, #tifuse's input) take the new stream after the end of the old one; #tifuse moves
 * the new stream's timestamps, which start again at 0, to the instant it joins at. Statistics:
 * #ticlusterlinksrc:connections counts the senders' streams so far. With #ticlusterlinksrc:port 0
 * it listens on a free port (#ticlusterlinksrc:current-port), the same one again after a sender
 * left.
 *
 * ## Example launch lines
 *
 * Two clusters' links fused into PLY files (the receiving half of pipelines/fusion-receiver.sh):
 * |[
 * gst-launch-1.0 tifuse name=f ! tiplyenc ! multifilesink location=cloud-%05d.ply \
 *   ticlusterlinksrc port=5100 ! tirgbddec ! queue ! f.sink_0 \
 *   ticlusterlinksrc port=5101 ! tirgbddec ! queue ! f.sink_1
 * ]|
 *
 * See also: #tifuse, #tirgbddec, #tirgbdenc
 */
#include <gst/gst.h>

#include "element_class.h"
#include "elements.h"
#include "gst/object_lock.h"
#include "param_flags.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_link_src_debug);
#define GST_CAT_DEFAULT ti_cluster_link_src_debug

#define TI_TYPE_CLUSTER_LINK_SRC (ti_cluster_link_src_get_type())
G_DECLARE_FINAL_TYPE(TiClusterLinkSrc, ti_cluster_link_src, TI, CLUSTER_LINK_SRC, GstBin)

namespace {

constexpr const char* kDefaultHost = "127.0.0.1";
constexpr int kDefaultPort = 4953;

enum { PROP_0, PROP_HOST, PROP_PORT, PROP_CURRENT_PORT, PROP_CONNECTIONS };

struct Impl {
  GstElement* server = nullptr;  // tcpserversrc, owned by the bin
  GstElement* depay = nullptr;   // gdpdepay, owned by the bin
  // Guarded by the object lock.
  guint64 connections = 0;  // streams started (stream-start events seen)
  bool ended = false;       // a stream ended: the next one is preceded by a flush
  bool stopping = false;    // going down: no restart
};

}  // namespace

struct _TiClusterLinkSrc {
  GstBin parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiClusterLinkSrc, ti_cluster_link_src, GST_TYPE_BIN)
GST_ELEMENT_REGISTER_DEFINE(ticlusterlinksrc, "ticlusterlinksrc", GST_RANK_NONE,
                            TI_TYPE_CLUSTER_LINK_SRC)

// Listens again: the server and the depayloader restarted from NULL (a new socket on the same
// port, an empty parser), on the element's own thread (gst_element_call_async).
static void restart_link(GstElement* element, gpointer) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(element);
  Impl& impl = *self->impl;
  if (ti::gst::with_lock(self, [&] { return impl.stopping; }))
    return;
  GST_INFO_OBJECT(self, "the sender left: listening again");
  // The same port again, also when the first one was any free port (port=0).
  int port = 0;
  g_object_get(impl.server, "current-port", &port, nullptr);
  gst_element_set_state(impl.server, GST_STATE_NULL);
  if (port > 0)
    g_object_set(impl.server, "port", port, nullptr);
  gst_element_set_state(impl.depay, GST_STATE_NULL);
  if (!gst_element_sync_state_with_parent(impl.depay) ||
      !gst_element_sync_state_with_parent(impl.server))
    GST_ELEMENT_ERROR(self, RESOURCE, OPEN_READ, ("Cannot listen again for the cluster's sender"),
                      ("restarting tcpserversrc failed"));
}

// The depayloader's events: an EOS ends the sender's stream (passed on) and starts listening
// again; the next stream-start is preceded by a flush downstream.
static GstPadProbeReturn on_depay_event(GstPad* pad, GstPadProbeInfo* info, gpointer data) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(data);
  Impl& impl = *self->impl;
  GstEvent* event = GST_PAD_PROBE_INFO_EVENT(info);
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
    ti::gst::with_lock(self, [&] { impl.ended = true; });
    gst_element_call_async(GST_ELEMENT(self), restart_link, nullptr, nullptr);
  } else if (GST_EVENT_TYPE(event) == GST_EVENT_STREAM_START) {
    bool flush = false;
    ti::gst::with_lock(self, [&] {
      flush = impl.ended;
      impl.ended = false;
      impl.connections++;
    });
    if (flush) {
      GST_INFO_OBJECT(self, "a sender's new stream: flushing the old one's end downstream");
      gst_pad_push_event(pad, gst_event_new_flush_start());
      gst_pad_push_event(pad, gst_event_new_flush_stop(TRUE));
    }
  }
  return GST_PAD_PROBE_OK;
}

static GstStateChangeReturn ti_cluster_link_src_change_state(GstElement* element,
                                                             GstStateChange transition) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(element);
  if (transition == GST_STATE_CHANGE_NULL_TO_READY && !self->impl->server) {
    GST_ELEMENT_ERROR(self, CORE, MISSING_PLUGIN,
                      ("tcpserversrc or gdpdepay is missing: the cluster link needs the tcp "
                       "plugin of gst-plugins-base and the gdp plugin of gst-plugins-bad"),
                      (nullptr));
    return GST_STATE_CHANGE_FAILURE;
  }
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    ti::gst::with_lock(self, [&] {
      self->impl->stopping = false;
      self->impl->ended = false;
      self->impl->connections = 0;
    });
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    ti::gst::with_lock(self, [&] { self->impl->stopping = true; });
  return GST_ELEMENT_CLASS(ti_cluster_link_src_parent_class)->change_state(element, transition);
}

static void ti_cluster_link_src_set_property(GObject* object, guint id, const GValue* value,
                                             GParamSpec* pspec) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(object);
  if (!self->impl->server)
    return;  // the start fails and says why
  switch (id) {
    case PROP_HOST:
      g_object_set_property(G_OBJECT(self->impl->server), "host", value);
      break;
    case PROP_PORT:
      g_object_set_property(G_OBJECT(self->impl->server), "port", value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
}

static void ti_cluster_link_src_get_property(GObject* object, guint id, GValue* value,
                                             GParamSpec* pspec) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(object);
  GObject* server = G_OBJECT(self->impl->server);
  switch (id) {
    case PROP_HOST:
      if (server)
        g_object_get_property(server, "host", value);
      break;
    case PROP_PORT:
      if (server)
        g_object_get_property(server, "port", value);
      break;
    case PROP_CURRENT_PORT:
      if (server)
        g_object_get_property(server, "current-port", value);
      break;
    case PROP_CONNECTIONS:
      g_value_set_uint64(value, ti::gst::with_lock(self, [&] { return self->impl->connections; }));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
}

static void ti_cluster_link_src_finalize(GObject* object) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(object);
  delete self->impl;
  self->impl = nullptr;
  G_OBJECT_CLASS(ti_cluster_link_src_parent_class)->finalize(object);
}

static void ti_cluster_link_src_class_init(TiClusterLinkSrcClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti_cluster_link_src_set_property;
  gobject_class->get_property = ti_cluster_link_src_get_property;
  gobject_class->finalize = ti_cluster_link_src_finalize;
  element_class->change_state = ti_cluster_link_src_change_state;

  g_object_class_install_property(
      gobject_class, PROP_HOST,
      g_param_spec_string("host", "Host", "The address to listen on (tcpserversrc's host)",
                          kDefaultHost, ti::plugin::kReadyOnly));
  g_object_class_install_property(
      gobject_class, PROP_PORT,
      g_param_spec_int("port", "Port",
                       "The TCP port to listen on for the cluster's sender, again after each "
                       "sender leaves (tcpserversrc's port; 0: any free port)",
                       0, 65535, kDefaultPort, ti::plugin::kReadyOnly));
  g_object_class_install_property(
      gobject_class, PROP_CURRENT_PORT,
      g_param_spec_int("current-port", "Current port",
                       "The port listened on (the chosen one with port=0), 0 before the start", 0,
                       65535, 0, ti::plugin::kReadOnly));
  g_object_class_install_property(
      gobject_class, PROP_CONNECTIONS,
      g_param_spec_uint64("connections", "Connections",
                          "Senders' streams started since the start (a restarted sender's "
                          "counts again)",
                          0, G_MAXUINT64, 0, ti::plugin::kReadOnly));

  static GstStaticPadTemplate src_template =
      GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  ti::plugin::set_metadata(element_class, "Cluster link receiver", "Source/Network",
                           "Receives one cluster's GDP stream over TCP and listens again when "
                           "its sender leaves, so that a restarted sender is taken back");
  GST_DEBUG_CATEGORY_INIT(ti_cluster_link_src_debug, "ticlusterlinksrc", 0,
                          "Cluster link receiver");
}

static void ti_cluster_link_src_init(TiClusterLinkSrc* self) {
  self->impl = new Impl();
  Impl& impl = *self->impl;
  impl.server = gst_element_factory_make("tcpserversrc", "server");
  impl.depay = gst_element_factory_make("gdpdepay", "depay");
  if (!impl.server || !impl.depay) {
    // Without its children the element fails its start, saying why (change_state).
    if (impl.server)
      gst_object_unref(impl.server);
    if (impl.depay)
      gst_object_unref(impl.depay);
    impl.server = impl.depay = nullptr;
    return;
  }
  g_object_set(impl.server, "host", kDefaultHost, "port", kDefaultPort, nullptr);
  gst_bin_add_many(GST_BIN(self), impl.server, impl.depay, nullptr);
  gst_element_link(impl.server, impl.depay);
  GstPad* depay_src = gst_element_get_static_pad(impl.depay, "src");
  gst_pad_add_probe(depay_src, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_depay_event, self, nullptr);
  GstPad* ghost = gst_ghost_pad_new_from_template(
      "src", depay_src, gst_element_class_get_pad_template(GST_ELEMENT_GET_CLASS(self), "src"));
  gst_object_unref(depay_src);
  gst_element_add_pad(GST_ELEMENT(self), ghost);
}
