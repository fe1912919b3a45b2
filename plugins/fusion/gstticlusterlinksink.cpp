/**
 * SECTION:element-ticlusterlinksink
 * @title: ticlusterlinksink
 *
 * A cluster computer's end of the cluster link: serialises its stream with GDP (caps with the
 * calibration, timestamps, events) and sends it to the fusion machine's #ticlusterlinksrc, over
 * plain TCP or, for a link that leaves the capture room, over SRT encrypted with a passphrase.
 *
 * A bin of `gdppay` and `tcpclientsink` (#ticlusterlinksink:transport `tcp`, the default) or
 * `srtsink` (`srt`, as SRT caller to #ticlusterlinksink:host and #ticlusterlinksink:port, in SRT's
 * file mode: reliable and in order, nothing dropped). With `srt` the passphrase comes from
 * #ticlusterlinksink:passphrase-file, a file only its owner can read (made with
 * `(umask 077; head -c 30 /dev/urandom | base64 > link.pass)`), the same file at both ends; it is
 * never a property, never on a command line, never logged. transport=srt without a passphrase
 * file fails the start with an error saying so, unless #ticlusterlinksink:insecure is set (no
 * encryption). A file others can read, of another owner or without a passphrase of 10 to 79
 * characters fails the start with an error naming the file. #ticlusterlinksink:key-length is
 * the AES key length SRT derives from the passphrase (16, 24 or 32 bytes).
 *
 * The sink is synchronised to the clock (as `tcpclientsink`), so the synthetic studio's frames are
 * paced to their timestamps. A receiver with another passphrase refuses the connection: the start
 * fails with srtsink's error `Failed to authenticate: Incorrect passphrase`. A connection that
 * breaks fails the element too (no reconnection in the middle of the GDP stream): the sender is
 * started again as a whole, and #ticlusterlinksrc takes it back. At the end of the stream the
 * element waits until SRT has sent everything (srtsink closes its socket without waiting), at most
 * #ticlusterlinksink:linger-timeout.
 *
 * ## Example launch lines
 *
 * One cluster's depth and colour to the fusion machine over TCP (pipelines/cluster-sender.sh):
 * |[
 * gst-launch-1.0 tistudiosrc cluster=3 output=rgbd num-buffers=100 ! tirgbdenc ! \
 *   ticlusterlinksink host=127.0.0.1 port=5103
 * ]|
 *
 * The same over SRT, encrypted (pipelines/cluster-sender.sh --passphrase-file link.pass):
 * |[
 * gst-launch-1.0 tistudiosrc cluster=3 output=rgbd num-buffers=100 ! tirgbdenc ! \
 *   ticlusterlinksink host=127.0.0.1 port=5103 transport=srt passphrase-file=link.pass
 * ]|
 *
 * See also: #ticlusterlinksrc, #tirgbdenc, #tifuse
 */
#include <gst/gst.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>

#include "cluster_link.h"
#include "element_class.h"
#include "elements.h"
#include "gst/object_lock.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_link_sink_debug);
#define GST_CAT_DEFAULT ti_cluster_link_sink_debug

#define TI_TYPE_CLUSTER_LINK_SINK (ti_cluster_link_sink_get_type())
G_DECLARE_FINAL_TYPE(TiClusterLinkSink, ti_cluster_link_sink, TI, CLUSTER_LINK_SINK, GstBin)

namespace {

constexpr guint kDefaultLingerMs = 30000;

struct Settings {
  ti::plugin::LinkSettings link;
  guint linger_timeout_ms = kDefaultLingerMs;
};

struct Impl {
  Settings settings;           // guarded by the object lock
  GstElement* pay = nullptr;   // gdppay, owned by the bin
  GstElement* sink = nullptr;  // tcpclientsink or srtsink, owned by the bin
  TiLinkTransport sink_transport = TI_LINK_TRANSPORT_TCP;
  GstPad* ghost = nullptr;  // the bin's sink pad, owned by the bin
  // The end of an SRT stream: whether it is being finished (srtsink's errors are then the
  // receiver's close), and whether the element is going down.
  std::mutex mutex;
  std::condition_variable stopped;
  bool finishing = false;
  bool stopping = false;
};

}  // namespace

struct _TiClusterLinkSink {
  GstBin parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiClusterLinkSink, ti_cluster_link_sink, GST_TYPE_BIN)
GST_ELEMENT_REGISTER_DEFINE(ticlusterlinksink, "ticlusterlinksink", GST_RANK_NONE,
                            TI_TYPE_CLUSTER_LINK_SINK)

static ti::plugin::PropertyTable<Impl> properties;

namespace {

// The end of an SRT stream. srtsink closes its socket at once at the end, and srtsrc ends its
// stream as soon as it sees the connection closed, dropping what SRT still held for it. So the
// sender marks the end in the stream (ti::plugin::kLinkEndEvent, after the last frame) and
// keeps the connection until the receiver, having read everything up to the mark, closes it:
// the mark is sent again every 100 ms until srtsink can no longer send it, at most the linger
// timeout (then a warning). A state change down ends the wait.
void finish_srt_stream(TiClusterLinkSink* self) {
  Impl& impl = *self->impl;
  const guint timeout_ms =
      ti::gst::with_lock(self, [&] { return impl.settings.linger_timeout_ms; });
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + std::chrono::milliseconds(timeout_ms);
  GstPad* pay_sink = gst_element_get_static_pad(impl.pay, "sink");
  {
    const std::lock_guard lock(impl.mutex);
    impl.finishing = true;
  }
  bool closed = false;
  while (!closed) {
    // FALSE once srtsink cannot send: the receiver closed the connection.
    closed = !gst_pad_send_event(pay_sink, ti::plugin::link_end_event());
    std::unique_lock lock(impl.mutex);
    if (closed || impl.stopping)
      break;
    if (clock::now() >= deadline) {
      GST_ELEMENT_WARNING(self, RESOURCE, WRITE,
                          ("The cluster link's last frames may not have reached the receiver"),
                          ("the receiver did not close the SRT connection within "
                           "linger-timeout (%u ms) after the end of the stream",
                           timeout_ms));
      break;
    }
    impl.stopped.wait_for(lock, std::chrono::milliseconds(100));
  }
  gst_object_unref(pay_sink);
  if (closed)
    GST_INFO_OBJECT(self, "end of stream: the receiver took it and closed the connection");
}

// gdppay's input: the end of an SRT stream is finished before gdppay takes it.
GstPadProbeReturn on_pay_event(GstPad*, GstPadProbeInfo* info, gpointer data) {
  TiClusterLinkSink* self = TI_CLUSTER_LINK_SINK(data);
  if (GST_EVENT_TYPE(GST_PAD_PROBE_INFO_EVENT(info)) == GST_EVENT_EOS && self->impl->sink &&
      self->impl->sink_transport == TI_LINK_TRANSPORT_SRT)
    finish_srt_stream(self);
  return GST_PAD_PROBE_OK;
}

// srtsink's input: gdppay's caps carry its header packets as a streamheader, which srtsink would
// send whole, as single SRT messages, too large for SRT's live mode (1316 bytes). Without it,
// srtsink sends the header buffers as it sends any other, cut to the message size.
GstPadProbeReturn on_srt_sink_event(GstPad*, GstPadProbeInfo* info, gpointer) {
  GstEvent* event = GST_PAD_PROBE_INFO_EVENT(info);
  if (GST_EVENT_TYPE(event) != GST_EVENT_CAPS)
    return GST_PAD_PROBE_OK;
  GstCaps* caps = nullptr;
  gst_event_parse_caps(event, &caps);
  GstCaps* plain = gst_caps_copy(caps);
  for (guint i = 0; i < gst_caps_get_size(plain); ++i)
    gst_structure_remove_field(gst_caps_get_structure(plain, i), "streamheader");
  gst_event_unref(event);
  GST_PAD_PROBE_INFO_DATA(info) = gst_event_new_caps(plain);
  gst_caps_unref(plain);
  return GST_PAD_PROBE_OK;
}

// The sink for the settings' transport, in place of the one there (NULL -> READY).
bool build_sink(TiClusterLinkSink* self, const Settings& settings) {
  Impl& impl = *self->impl;
  bool made = false;
  GstElement* sink = ti::plugin::transport_element(
      GST_ELEMENT(self), impl.sink, impl.sink_transport, settings.link, false, &made);
  impl.sink = sink;
  if (!sink)
    return false;
  impl.sink_transport = settings.link.transport;
  if (made) {
    gst_element_link(impl.pay, sink);
    if (settings.link.transport == TI_LINK_TRANSPORT_SRT) {
      GstPad* pad = gst_element_get_static_pad(sink, "sink");
      gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_srt_sink_event, nullptr,
                        nullptr);
      gst_object_unref(pad);
    }
  }
  return ti::plugin::configure_transport(GST_ELEMENT(self), sink, settings.link, false);
}

}  // namespace

static GstStateChangeReturn ti_cluster_link_sink_change_state(GstElement* element,
                                                              GstStateChange transition) {
  TiClusterLinkSink* self = TI_CLUSTER_LINK_SINK(element);
  Impl& impl = *self->impl;
  if (transition == GST_STATE_CHANGE_NULL_TO_READY) {
    const Settings settings = ti::gst::locked_copy(self, impl.settings);
    if (!ti::plugin::check_link_start(GST_ELEMENT(self), impl.pay, "gdppay", settings.link))
      return GST_STATE_CHANGE_FAILURE;
    if (!build_sink(self, settings))
      return GST_STATE_CHANGE_FAILURE;
  }
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    const std::lock_guard lock(impl.mutex);
    impl.finishing = false;
    impl.stopping = false;
  }
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    const std::lock_guard lock(impl.mutex);
    impl.stopping = true;
    impl.stopped.notify_all();
  }
  return GST_ELEMENT_CLASS(ti_cluster_link_sink_parent_class)->change_state(element, transition);
}

// srtsink's error once the receiver closed the connection at the end of the stream is the end,
// not an error.
static void ti_cluster_link_sink_handle_message(GstBin* bin, GstMessage* message) {
  TiClusterLinkSink* self = TI_CLUSTER_LINK_SINK(bin);
  Impl& impl = *self->impl;
  if (GST_MESSAGE_TYPE(message) == GST_MESSAGE_ERROR &&
      GST_MESSAGE_SRC(message) == GST_OBJECT(impl.sink)) {
    bool finishing = false;
    {
      const std::lock_guard lock(impl.mutex);
      finishing = impl.finishing;
    }
    if (finishing) {
      GST_DEBUG_OBJECT(self, "srtsink's error after the end of the stream: the receiver closed");
      gst_message_unref(message);
      return;
    }
  }
  GST_BIN_CLASS(ti_cluster_link_sink_parent_class)->handle_message(bin, message);
}

static void ti_cluster_link_sink_class_init(TiClusterLinkSinkClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiClusterLinkSink, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiClusterLinkSink, properties>;
  gobject_class->finalize =
      ti::plugin::finalize_impl<TiClusterLinkSink, &ti_cluster_link_sink_parent_class>;
  element_class->change_state = ti_cluster_link_sink_change_state;
  GST_BIN_CLASS(klass)->handle_message = ti_cluster_link_sink_handle_message;

  ti::plugin::add_link_properties(properties, gobject_class, &Settings::link,
                                  "The fusion machine's address (the receiver's host)",
                                  "The receiver's port for this cluster");
  properties.add(gobject_class,
                 g_param_spec_uint("linger-timeout", "Linger timeout",
                                   "With transport=srt: how long the end of the stream waits, "
                                   "in ms, for SRT to send what it still holds before the "
                                   "socket closes (the element warns when that is not enough)",
                                   0, G_MAXUINT, kDefaultLingerMs, ti::plugin::kReadyOnly),
                 &Settings::linger_timeout_ms);
  gst_type_mark_as_plugin_api(TI_TYPE_LINK_TRANSPORT, (GstPluginAPIFlags)0);

  static GstStaticPadTemplate sink_template =
      GST_STATIC_PAD_TEMPLATE("sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS_ANY);
  gst_element_class_add_static_pad_template(element_class, &sink_template);
  ti::plugin::set_metadata(element_class, "Cluster link sender", "Sink/Network",
                           "Sends one cluster's stream as GDP to the fusion machine over TCP, "
                           "or over SRT encrypted with a passphrase from a file");
  GST_DEBUG_CATEGORY_INIT(ti_cluster_link_sink_debug, "ticlusterlinksink", 0,
                          "Cluster link sender");
}

static void ti_cluster_link_sink_init(TiClusterLinkSink* self) {
  self->impl = new Impl();
  Impl& impl = *self->impl;
  impl.ghost = gst_ghost_pad_new_no_target_from_template(
      "sink", gst_element_class_get_pad_template(GST_ELEMENT_GET_CLASS(self), "sink"));
  gst_element_add_pad(GST_ELEMENT(self), impl.ghost);
  impl.pay = gst_element_factory_make("gdppay", "pay");
  if (!impl.pay)
    return;  // the start fails and says why (change_state)
  gst_bin_add(GST_BIN(self), impl.pay);
  GstPad* pay_sink = gst_element_get_static_pad(impl.pay, "sink");
  gst_ghost_pad_set_target(GST_GHOST_PAD(impl.ghost), pay_sink);
  gst_pad_add_probe(pay_sink, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, on_pay_event, self, nullptr);
  gst_object_unref(pay_sink);
}
