/**
 * SECTION:element-ticlusterlinksrc
 * @title: ticlusterlinksrc
 *
 * The fusion machine's end of one cluster link: listens for a cluster sender's GDP stream
 * (#ticlusterlinksink, or `tirgbdenc ! gdppay ! tcpclientsink` on the cluster computer) over TCP
 * or SRT, gives its buffers and events, and listens again when the sender leaves, so that a
 * sender that died and was started again is taken back.
 *
 * A bin of `tcpserversrc` (#ticlusterlinksrc:transport `tcp`, the default) or `srtsrc` (`srt`,
 * as SRT listener on #ticlusterlinksrc:host and #ticlusterlinksrc:port, in SRT's file mode:
 * reliable and in order, nothing dropped) and `gdpdepay`. When the sender's connection closes
 * (with SRT also when the sender is silent for SRT's peer idle timeout, 5 s), its stream ends
 * (EOS: #tifuse goes on without the cluster); the element then listens on the same port again.
 * The next sender's stream is preceded by a flush, so that the elements downstream (a queue,
 * #tirgbddec, #tifuse's input) take the new stream after the end of the old one; #tifuse moves
 * the new stream's timestamps, which start again at 0, to the instant it joins at. Statistics:
 * #ticlusterlinksrc:connections counts the senders' streams so far. With #ticlusterlinksrc:port 0
 * and tcp it listens on a free port (#ticlusterlinksrc:current-port), the same one again after a
 * sender left.
 *
 * With `srt` the link is encrypted with the passphrase of #ticlusterlinksrc:passphrase-file, a
 * file only its owner can read (made with `(umask 077; head -c 30 /dev/urandom | base64 >
 * link.pass)`), the same file as the senders'; it is never a property, never on a command line,
 * never logged. transport=srt without a passphrase file fails the start with an error saying so,
 * unless #ticlusterlinksrc:insecure is set (no encryption). A file others can read, of another
 * owner or without a passphrase of 10 to 79 characters fails the start with an error naming the
 * file. A sender with another passphrase (or none) is refused by SRT's handshake and nothing of
 * it is received; the element posts a warning naming its address (`A sender at 127.0.0.1:40312
 * could not connect: the SRT handshake failed, most likely because its passphrase is not the one
 * in link.pass`) and goes on listening. Like `tcpserversrc`, the element is not live, whichever
 * the transport: #tifuse waits for every connected cluster.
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
 * The same over SRT, encrypted (pipelines/fusion-receiver.sh --passphrase-file link.pass):
 * |[
 * gst-launch-1.0 tifuse name=f ! tiplyenc ! multifilesink location=cloud-%05d.ply \
 *   ticlusterlinksrc port=5100 transport=srt passphrase-file=link.pass ! tirgbddec ! queue ! \
 *   f.sink_0 \
 *   ticlusterlinksrc port=5101 transport=srt passphrase-file=link.pass ! tirgbddec ! queue ! \
 *   f.sink_1
 * ]|
 *
 * See also: #ticlusterlinksink, #tifuse, #tirgbddec, #tirgbdenc
 */
#include <gst/gst.h>

#include <exception>
#include <utility>

#include "cluster_link.h"
#include "element_class.h"
#include "elements.h"
#include "gst/object_lock.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_link_src_debug);
#define GST_CAT_DEFAULT ti_cluster_link_src_debug

#define TI_TYPE_CLUSTER_LINK_SRC (ti_cluster_link_src_get_type())
G_DECLARE_FINAL_TYPE(TiClusterLinkSrc, ti_cluster_link_src, TI, CLUSTER_LINK_SRC, GstBin)

namespace {

// How long after a sender's connection request its handshake must have succeeded; later, the
// element says that it failed.
constexpr GstClockTime kHandshakeTime = 2 * GST_SECOND;
// At most one warning about failed handshakes this often.
constexpr GstClockTime kHandshakeWarningEvery = 5 * GST_SECOND;

struct Settings {
  ti::plugin::LinkSettings link;
};

struct Impl {
  Settings settings;             // guarded by the object lock
  GstElement* server = nullptr;  // tcpserversrc or srtsrc, owned by the bin
  TiLinkTransport server_transport = TI_LINK_TRANSPORT_TCP;
  GstElement* depay = nullptr;  // gdpdepay, owned by the bin
  GstPad* ghost = nullptr;      // the bin's src pad, owned by the bin
  // Guarded by the object lock.
  guint64 connections = 0;      // streams started (stream-start events seen)
  bool ended = false;           // a stream ended: the next one is preceded by a flush
  bool stopping = false;        // going down: no restart
  bool marked = false;          // the stream ended with the sender's mark (SRT)
  bool forwarding_end = false;  // the EOS in place of the mark is on its way
  int listened_port = 0;        // the SRT port listened on
  // SRT handshakes: requests seen, and the number of requests when a caller was last added.
  guint64 requests = 0;
  guint64 requests_when_added = 0;
  GstClockTime last_warning = GST_CLOCK_TIME_NONE;
  std::string passphrase_file;  // for the warning
};

}  // namespace

struct _TiClusterLinkSrc {
  GstBin parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiClusterLinkSrc, ti_cluster_link_src, GST_TYPE_BIN)
GST_ELEMENT_REGISTER_DEFINE(ticlusterlinksrc, "ticlusterlinksrc", GST_RANK_NONE,
                            TI_TYPE_CLUSTER_LINK_SRC)

static ti::plugin::PropertyTable<Impl> properties;

// Listens again: the server and the depayloader restarted from NULL (a new socket on the same
// port, an empty parser), on the element's own thread (gst_element_call_async).
static void restart_link(GstElement* element, gpointer) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(element);
  Impl& impl = *self->impl;
  if (ti::gst::with_lock(self, [&] { return impl.stopping; }))
    return;
  GST_INFO_OBJECT(self, "the sender left: listening again");
  // The same port again, also when the first one was any free port (port=0, tcp only).
  int port = 0;
  if (impl.server_transport == TI_LINK_TRANSPORT_TCP)
    g_object_get(impl.server, "current-port", &port, nullptr);
  gst_element_set_state(impl.server, GST_STATE_NULL);
  if (port > 0)
    g_object_set(impl.server, "port", port, nullptr);
  gst_element_set_state(impl.depay, GST_STATE_NULL);
  if (!gst_element_sync_state_with_parent(impl.depay) ||
      !gst_element_sync_state_with_parent(impl.server))
    GST_ELEMENT_ERROR(
        self, RESOURCE, OPEN_READ, ("Cannot listen again for the cluster's sender"),
        ("restarting %s failed", GST_OBJECT_NAME(gst_element_get_factory(impl.server))));
  else
    GST_INFO_OBJECT(self, "listening again for the next sender");
  // The old connection's srtsrc is gone: an end from now on is a new connection's.
  ti::gst::with_lock(self, [&] { impl.marked = false; });
}

// The depayloader's events: an EOS ends the sender's stream (passed on) and starts listening
// again; the next stream-start is preceded by a flush downstream.
static GstPadProbeReturn on_depay_event(GstPad* pad, GstPadProbeInfo* info, gpointer data) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(data);
  Impl& impl = *self->impl;
  GstEvent* event = GST_PAD_PROBE_INFO_EVENT(info);
  // A sender's end mark (over SRT) ends its stream: an EOS in its place, and listening again,
  // whose close of the connection tells the sender that everything arrived. The sender repeats
  // its mark until then, and srtsrc ends the stream once more when it sees the connection
  // closed: both are dropped.
  if (ti::plugin::is_link_end_event(event)) {
    const bool first = ti::gst::with_lock(self, [&] {
      if (impl.marked)
        return false;
      impl.marked = impl.ended = impl.forwarding_end = true;
      return true;
    });
    if (first) {
      GST_INFO_OBJECT(self, "the sender marked the end of its stream");
      gst_pad_push_event(pad, gst_event_new_eos());
      ti::gst::with_lock(self, [&] { impl.forwarding_end = false; });
      gst_element_call_async(GST_ELEMENT(self), restart_link, nullptr, nullptr);
    }
    return GST_PAD_PROBE_DROP;
  }
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
    enum { kPass, kDrop, kRestart };
    const int what = ti::gst::with_lock(self, [&] {
      if (impl.forwarding_end)
        return kPass;  // the mark's own EOS
      if (impl.marked)
        return kDrop;  // srtsrc's end after the mark
      impl.ended = true;
      return kRestart;
    });
    if (what == kDrop)
      return GST_PAD_PROBE_DROP;
    if (what == kRestart)
      gst_element_call_async(GST_ELEMENT(self), restart_link, nullptr, nullptr);
  } else if (GST_EVENT_TYPE(event) == GST_EVENT_STREAM_START) {
    bool flush = false;
    ti::gst::with_lock(self, [&] {
      flush = impl.ended;
      impl.ended = impl.marked = false;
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

namespace {

struct HandshakeCheck {
  TiClusterLinkSrc* self;  // a reference
  guint64 request;         // the request's number
  std::string address;
};

// kHandshakeTime after a connection request: a warning when no caller was added since.
gboolean check_handshake(GstClock* clock, GstClockTime, GstClockID, gpointer data) {
  auto* check = static_cast<HandshakeCheck*>(data);
  TiClusterLinkSrc* self = check->self;
  Impl& impl = *self->impl;
  const GstClockTime now = gst_clock_get_time(clock);
  std::string file;
  const bool warn = ti::gst::with_lock(self, [&] {
    if (impl.stopping || impl.requests_when_added >= check->request)
      return false;
    if (GST_CLOCK_TIME_IS_VALID(impl.last_warning) &&
        now < impl.last_warning + kHandshakeWarningEvery)
      return false;
    impl.last_warning = now;
    file = impl.passphrase_file;
    return true;
  });
  if (warn) {
    if (file.empty())
      GST_ELEMENT_WARNING(self, RESOURCE, NOT_AUTHORIZED,
                          ("A sender at %s could not connect: the SRT handshake failed, most "
                           "likely because it uses a passphrase and this link has none "
                           "(insecure=true)",
                           check->address.c_str()),
                          (nullptr));
    else
      GST_ELEMENT_WARNING(self, RESOURCE, NOT_AUTHORIZED,
                          ("A sender at %s could not connect: the SRT handshake failed, most "
                           "likely because its passphrase is not the one in %s (or it has none)",
                           check->address.c_str(), file.c_str()),
                          (nullptr));
  }
  return TRUE;
}

void free_handshake_check(gpointer data) {
  auto* check = static_cast<HandshakeCheck*>(data);
  gst_object_unref(check->self);
  delete check;
}

// srtsrc's "caller-connecting", on SRT's thread: a handshake starts. It is accepted here; SRT
// itself refuses a wrong passphrase after this, and then no "caller-added" follows.
gboolean on_caller_connecting(GstElement*, GSocketAddress* address, gchar*, gpointer data) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(data);
  Impl& impl = *self->impl;
  const guint64 request = ti::gst::with_lock(self, [&] { return ++impl.requests; });
  GstClock* clock = gst_system_clock_obtain();
  GstClockID id = gst_clock_new_single_shot_id(clock, gst_clock_get_time(clock) + kHandshakeTime);
  auto* check = new HandshakeCheck{static_cast<TiClusterLinkSrc*>(gst_object_ref(self)), request,
                                   ti::plugin::socket_address_text(address)};
  GST_DEBUG_OBJECT(self, "connection request %" G_GUINT64_FORMAT " from %s", request,
                   check->address.c_str());
  gst_clock_id_wait_async(id, check_handshake, check, free_handshake_check);
  gst_clock_id_unref(id);
  gst_object_unref(clock);
  return TRUE;
}

void on_caller_added(GstElement*, gint, GSocketAddress* address, gpointer data) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(data);
  Impl& impl = *self->impl;
  ti::gst::with_lock(self, [&] { impl.requests_when_added = impl.requests; });
  GST_INFO_OBJECT(self, "sender %s connected over SRT",
                  ti::plugin::socket_address_text(address).c_str());
}

// With SRT the bin answers the latency query itself: not live, as with tcpserversrc, so that
// tifuse waits for every connected cluster (srtsrc says it is live, with SRT's latency).
gboolean on_src_query(GstPad* pad, GstObject* parent, GstQuery* query) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(parent);
  if (GST_QUERY_TYPE(query) == GST_QUERY_LATENCY &&
      self->impl->server_transport == TI_LINK_TRANSPORT_SRT && self->impl->server) {
    gst_query_set_latency(query, FALSE, 0, GST_CLOCK_TIME_NONE);
    return TRUE;
  }
  return gst_pad_query_default(pad, parent, query);
}

// The server for the settings' transport, in place of the one there (NULL -> READY).
bool build_server(TiClusterLinkSrc* self, const Settings& settings) {
  Impl& impl = *self->impl;
  const ti::plugin::LinkSettings& link = settings.link;
  bool made = false;
  GstElement* server = ti::plugin::transport_element(GST_ELEMENT(self), impl.server,
                                                     impl.server_transport, link, true, &made);
  impl.server = server;
  if (!server)
    return false;
  impl.server_transport = link.transport;
  if (made) {
    gst_element_link(server, impl.depay);
    if (link.transport == TI_LINK_TRANSPORT_SRT) {
      // srtsrc emits caller-connecting only once authentication is set (its default, TRUE, is
      // not what it starts with).
      g_object_set(server, "authentication", TRUE, nullptr);
      g_signal_connect(server, "caller-connecting", G_CALLBACK(on_caller_connecting), self);
      g_signal_connect(server, "caller-added", G_CALLBACK(on_caller_added), self);
    }
  }
  if (!ti::plugin::configure_transport(GST_ELEMENT(self), server, link, true))
    return false;
  ti::gst::with_lock(self, [&] {
    impl.listened_port = link.port;
    impl.passphrase_file = link.passphrase_file;
  });
  return true;
}

}  // namespace

static GstStateChangeReturn ti_cluster_link_src_change_state(GstElement* element,
                                                             GstStateChange transition) {
  TiClusterLinkSrc* self = TI_CLUSTER_LINK_SRC(element);
  Impl& impl = *self->impl;
  if (transition == GST_STATE_CHANGE_NULL_TO_READY) {
    const Settings settings = ti::gst::locked_copy(self, impl.settings);
    if (!ti::plugin::check_link_start(GST_ELEMENT(self), impl.depay, "gdpdepay", settings.link))
      return GST_STATE_CHANGE_FAILURE;
    if (!build_server(self, settings))
      return GST_STATE_CHANGE_FAILURE;
  }
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    ti::gst::with_lock(self, [&] {
      impl.stopping = false;
      impl.ended = impl.marked = impl.forwarding_end = false;
      impl.connections = 0;
      impl.requests = impl.requests_when_added = 0;
      impl.last_warning = GST_CLOCK_TIME_NONE;
    });
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    ti::gst::with_lock(self, [&] { impl.stopping = true; });
  return GST_ELEMENT_CLASS(ti_cluster_link_src_parent_class)->change_state(element, transition);
}

static void ti_cluster_link_src_class_init(TiClusterLinkSrcClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiClusterLinkSrc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiClusterLinkSrc, properties>;
  gobject_class->finalize =
      ti::plugin::finalize_impl<TiClusterLinkSrc, &ti_cluster_link_src_parent_class>;
  element_class->change_state = ti_cluster_link_src_change_state;

  ti::plugin::add_link_properties(
      properties, gobject_class, &Settings::link,
      "The address to listen on (tcpserversrc's host, srtsrc's localaddress)",
      "The port to listen on for the cluster's sender, again after each sender leaves (TCP or "
      "UDP; 0: any free port, tcp only)");
  properties.add_read_only_unlocked(
      gobject_class,
      g_param_spec_int("current-port", "Current port",
                       "The port listened on (the chosen one with port=0), 0 before the start", 0,
                       65535, 0, ti::plugin::kReadOnly),
      [](GObject* object, GValue* value) {
        Impl& impl = *TI_CLUSTER_LINK_SRC(object)->impl;
        int port = 0;
        if (impl.server && impl.server_transport == TI_LINK_TRANSPORT_TCP)
          g_object_get(impl.server, "current-port", &port, nullptr);
        else if (impl.server)
          port = ti::gst::with_lock(object, [&] { return impl.listened_port; });
        g_value_set_int(value, port);
      });
  properties.add_read_only(
      gobject_class,
      g_param_spec_uint64("connections", "Connections",
                          "Senders' streams started since the start (a restarted sender's "
                          "counts again)",
                          0, G_MAXUINT64, 0, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) { g_value_set_uint64(value, impl.connections); });
  gst_type_mark_as_plugin_api(TI_TYPE_LINK_TRANSPORT, (GstPluginAPIFlags)0);

  static GstStaticPadTemplate src_template =
      GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  ti::plugin::set_metadata(element_class, "Cluster link receiver", "Source/Network",
                           "Receives one cluster's GDP stream over TCP, or over SRT encrypted "
                           "with a passphrase from a file, and listens again when its sender "
                           "leaves, so that a restarted sender is taken back");
  GST_DEBUG_CATEGORY_INIT(ti_cluster_link_src_debug, "ticlusterlinksrc", 0,
                          "Cluster link receiver");
}

static void ti_cluster_link_src_init(TiClusterLinkSrc* self) {
  self->impl = new Impl();
  Impl& impl = *self->impl;
  impl.ghost = gst_ghost_pad_new_no_target_from_template(
      "src", gst_element_class_get_pad_template(GST_ELEMENT_GET_CLASS(self), "src"));
  gst_pad_set_query_function(impl.ghost, on_src_query);
  gst_element_add_pad(GST_ELEMENT(self), impl.ghost);
  impl.depay = gst_element_factory_make("gdpdepay", "depay");
  if (!impl.depay)
    return;  // the start fails and says why (change_state)
  gst_bin_add(GST_BIN(self), impl.depay);
  GstPad* depay_src = gst_element_get_static_pad(impl.depay, "src");
  gst_pad_add_probe(depay_src, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_depay_event, self, nullptr);
  gst_ghost_pad_set_target(GST_GHOST_PAD(impl.ghost), depay_src);
  gst_object_unref(depay_src);
}
