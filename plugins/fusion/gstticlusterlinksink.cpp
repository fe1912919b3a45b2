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
  // The end of an SRT stream: bytes handed to srtsink, and whether the element is going down.
  std::mutex mutex;
  std::condition_variable stopped;
  guint64 bytes_in = 0;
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

guint64 stat_u64(const GstStructure* s, const char* field) {
  guint64 v = 0;
  if (s && gst_structure_get_uint64(s, field, &v))
    return v;
  gint64 i = 0;
  if (s && gst_structure_get_int64(s, field, &i) && i > 0)
    return guint64(i);
  return 0;
}

// Whether SRT has sent every byte handed to srtsink and retransmitted nothing for a while (the
// receiver acknowledges every 10 ms and asks for what it lacks; srtsink's stats do not say what
// is acknowledged). bytes-sent counts each packet's payload and its 44 bytes of IPv4, UDP and SRT
// headers, retransmissions included.
struct SendProgress {
  guint64 payload = 0;  // bytes of payload sent once
  guint64 retransmitted = 0;
};

SendProgress send_progress(GstElement* sink) {
  GstStructure* stats = nullptr;
  g_object_get(sink, "stats", &stats, nullptr);
  const guint64 bytes = stat_u64(stats, "bytes-sent");
  const guint64 packets = stat_u64(stats, "packets-sent");
  const guint64 re_bytes = stat_u64(stats, "bytes-retransmitted");
  const guint64 re_packets = stat_u64(stats, "packets-retransmitted");
  if (stats)
    gst_structure_free(stats);
  SendProgress p;
  constexpr guint64 kHeaderBytes = 44;
  const guint64 once_bytes = bytes > re_bytes ? bytes - re_bytes : 0;
  const guint64 once_packets = packets > re_packets ? packets - re_packets : 0;
  p.payload =
      once_bytes > kHeaderBytes * once_packets ? once_bytes - kHeaderBytes * once_packets : 0;
  p.retransmitted = re_packets;
  return p;
}

// Holds the end of the stream until SRT has sent what it was given (srtsink closes its socket
// without lingering), at most the linger timeout; a state change down ends the wait.
void drain_srt(TiClusterLinkSink* self) {
  Impl& impl = *self->impl;
  const guint timeout_ms =
      ti::gst::with_lock(self, [&] { return impl.settings.linger_timeout_ms; });
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + std::chrono::milliseconds(timeout_ms);
  constexpr auto kQuiet = std::chrono::milliseconds(300);  // no retransmission for this long
  auto quiet_since = clock::now();
  guint64 last_retransmitted = 0;
  std::unique_lock lock(impl.mutex);
  while (!impl.stopping) {
    const guint64 in = impl.bytes_in;
    lock.unlock();
    const SendProgress p = send_progress(impl.sink);
    lock.lock();
    const auto now = clock::now();
    if (p.retransmitted != last_retransmitted) {
      last_retransmitted = p.retransmitted;
      quiet_since = now;
    }
    if (p.payload >= in && now - quiet_since >= kQuiet) {
      GST_INFO_OBJECT(self, "end of stream: SRT sent all %" G_GUINT64_FORMAT " bytes", in);
      return;
    }
    if (now >= deadline) {
      GST_ELEMENT_WARNING(self, RESOURCE, WRITE,
                          ("The cluster link's last data may not have reached the receiver"),
                          ("SRT sent %" G_GUINT64_FORMAT " of %" G_GUINT64_FORMAT
                           " bytes within linger-timeout (%u ms)",
                           p.payload, in, timeout_ms));
      return;
    }
    impl.stopped.wait_for(lock, std::chrono::milliseconds(20));
  }
}

GstPadProbeReturn on_srt_sink_data(GstPad*, GstPadProbeInfo* info, gpointer data) {
  TiClusterLinkSink* self = TI_CLUSTER_LINK_SINK(data);
  Impl& impl = *self->impl;
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    const std::lock_guard lock(impl.mutex);
    impl.bytes_in += gst_buffer_get_size(GST_PAD_PROBE_INFO_BUFFER(info));
  } else if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
    const std::lock_guard lock(impl.mutex);
    impl.bytes_in += gst_buffer_list_calculate_size(GST_PAD_PROBE_INFO_BUFFER_LIST(info));
  } else if (info->type & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    GstEvent* event = GST_PAD_PROBE_INFO_EVENT(info);
    if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
      drain_srt(self);
    } else if (GST_EVENT_TYPE(event) == GST_EVENT_CAPS) {
      // gdppay's caps carry its header packets as a streamheader, which srtsink would send
      // whole, as single SRT messages, too large for SRT's live mode (1316 bytes). Without it,
      // srtsink sends the header buffers as it sends any other, cut to the message size.
      GstCaps* caps = nullptr;
      gst_event_parse_caps(event, &caps);
      GstCaps* plain = gst_caps_copy(caps);
      for (guint i = 0; i < gst_caps_get_size(plain); ++i)
        gst_structure_remove_field(gst_caps_get_structure(plain, i), "streamheader");
      gst_event_unref(event);
      GST_PAD_PROBE_INFO_DATA(info) = gst_event_new_caps(plain);
      gst_caps_unref(plain);
    }
  }
  return GST_PAD_PROBE_OK;
}

// The sink for the settings' transport, in place of the one there (NULL -> READY).
bool build_sink(TiClusterLinkSink* self, const Settings& settings) {
  Impl& impl = *self->impl;
  const ti::plugin::LinkSettings& link = settings.link;
  if (impl.sink && impl.sink_transport != link.transport) {
    gst_bin_remove(GST_BIN(self), impl.sink);
    impl.sink = nullptr;
  }
  if (!impl.sink) {
    const bool srt = link.transport == TI_LINK_TRANSPORT_SRT;
    const char* factory = srt ? "srtsink" : "tcpclientsink";
    GstElement* sink = gst_element_factory_make(factory, "sink");
    if (!sink) {
      GST_ELEMENT_ERROR(
          self, CORE, MISSING_PLUGIN,
          ("%s is missing: transport=%s needs %s", factory, srt ? "srt" : "tcp",
           srt ? "the srt plugin of gst-plugins-bad" : "the tcp plugin of gst-plugins-base"),
          (nullptr));
      return false;
    }
    impl.sink = sink;
    impl.sink_transport = link.transport;
    gst_bin_add(GST_BIN(self), sink);
    gst_element_link(impl.pay, sink);
    if (srt) {
      GstPad* pad = gst_element_get_static_pad(sink, "sink");
      gst_pad_add_probe(
          pad,
          (GstPadProbeType)(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST |
                            GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM),
          on_srt_sink_data, self, nullptr);
      gst_object_unref(pad);
    }
  }
  if (link.transport == TI_LINK_TRANSPORT_TCP) {
    g_object_set(impl.sink, "host", link.host.c_str(), "port", link.port, nullptr);
    return true;
  }
  try {
    ti::plugin::configure_srt(GST_ELEMENT(self), impl.sink, link, false);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_AUTHORIZED, ("%s", e.what()), (nullptr));
    return false;
  }
  return true;
}

}  // namespace

static GstStateChangeReturn ti_cluster_link_sink_change_state(GstElement* element,
                                                              GstStateChange transition) {
  TiClusterLinkSink* self = TI_CLUSTER_LINK_SINK(element);
  Impl& impl = *self->impl;
  if (transition == GST_STATE_CHANGE_NULL_TO_READY) {
    if (!impl.pay) {
      GST_ELEMENT_ERROR(self, CORE, MISSING_PLUGIN,
                        ("gdppay is missing: the cluster link needs the gdp plugin of "
                         "gst-plugins-bad"),
                        (nullptr));
      return GST_STATE_CHANGE_FAILURE;
    }
    const Settings settings = ti::gst::locked_copy(self, impl.settings);
    const std::string problem = ti::plugin::link_settings_problem(settings.link);
    if (!problem.empty()) {
      GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s", problem.c_str()), (nullptr));
      return GST_STATE_CHANGE_FAILURE;
    }
    if (!build_sink(self, settings))
      return GST_STATE_CHANGE_FAILURE;
  }
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    const std::lock_guard lock(impl.mutex);
    impl.bytes_in = 0;
    impl.stopping = false;
  }
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    const std::lock_guard lock(impl.mutex);
    impl.stopping = true;
    impl.stopped.notify_all();
  }
  return GST_ELEMENT_CLASS(ti_cluster_link_sink_parent_class)->change_state(element, transition);
}

static void ti_cluster_link_sink_class_init(TiClusterLinkSinkClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiClusterLinkSink, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiClusterLinkSink, properties>;
  gobject_class->finalize =
      ti::plugin::finalize_impl<TiClusterLinkSink, &ti_cluster_link_sink_parent_class>;
  element_class->change_state = ti_cluster_link_sink_change_state;

  ti::plugin::add_link_properties(properties, gobject_class, &Settings::link,
                                  "The fusion machine's address (the receiver's host)",
                                  "The receiver's port for this cluster");
  properties.add(gobject_class,
                 g_param_spec_uint("linger-timeout", "Linger timeout",
                                   "With transport=srt: how long the end of the stream waits, "
                                   "in ms, for SRT to send what it still holds before the "
                                   "socket closes (a warning when that is not enough)",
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
  gst_object_unref(pay_sink);
}
