// The cluster link's transport settings and the set-up of its SRT children (cluster_link.h).
#include "cluster_link.h"

#include <gio/gio.h>
#include <string.h>

#include <atomic>
#include <exception>

#include "secure/master_key.h"

GST_DEBUG_CATEGORY_STATIC(ti_cluster_link_debug);
#define GST_CAT_DEFAULT ti_cluster_link_debug

namespace ti::plugin {

namespace {

// GStreamer's srt plugin writes its socket parameters, passphrase included, at DEBUG level
// (gstsrtobject.c, "Opening SRT socket with parameters"). Holds that category at INFO.
void keep_srt_log_free_of_the_passphrase(GstElement* self) {
  for (GSList* l = gst_debug_get_all_categories(); l; l = g_slist_delete_link(l, l)) {
    auto* category = static_cast<GstDebugCategory*>(l->data);
    if (strcmp(gst_debug_category_get_name(category), "srtobject") == 0 &&
        gst_debug_category_get_threshold(category) > GST_LEVEL_INFO) {
      gst_debug_category_set_threshold(category, GST_LEVEL_INFO);
      GST_WARNING_OBJECT(self,
                         "debug category srtobject held at INFO: at DEBUG it would write the "
                         "SRT passphrase into the log");
    }
  }
}

}  // namespace

std::string link_settings_problem(const LinkSettings& settings) {
  if (settings.transport == TI_LINK_TRANSPORT_TCP) {
    if (!settings.passphrase_file.empty())
      return "passphrase-file '" + settings.passphrase_file +
             "' is set but transport=tcp is not encrypted: set transport=srt";
    return "";
  }
  if (settings.passphrase_file.empty() && !settings.insecure)
    return "transport=srt needs passphrase-file (the link's passphrase), or insecure=true for a "
           "link without encryption";
  if (settings.key_length != 16 && settings.key_length != 24 && settings.key_length != 32)
    return "key-length " + std::to_string(settings.key_length) + ": SRT takes 16, 24 or 32";
  if (settings.port == 0)
    return "transport=srt needs a port (port 0, any free port, works with tcp only)";
  if (settings.host.empty())
    return "transport=srt needs a host";
  return "";
}

bool check_link_start(GstElement* self, GstElement* gdp, const char* gdp_factory,
                      const LinkSettings& settings) {
  if (!gdp) {
    GST_ELEMENT_ERROR(
        self, CORE, MISSING_PLUGIN,
        ("%s is missing: the cluster link needs the gdp plugin of gst-plugins-bad", gdp_factory),
        (nullptr));
    return false;
  }
  const std::string problem = link_settings_problem(settings);
  if (!problem.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s", problem.c_str()), (nullptr));
    return false;
  }
  return true;
}

GstElement* transport_element(GstElement* self, GstElement* current, TiLinkTransport current_kind,
                              const LinkSettings& settings, bool listener, bool* made) {
  *made = false;
  if (current && current_kind == settings.transport)
    return current;
  if (current)
    gst_bin_remove(GST_BIN(self), current);
  const bool srt = settings.transport == TI_LINK_TRANSPORT_SRT;
  const char* factory =
      srt ? (listener ? "srtsrc" : "srtsink") : (listener ? "tcpserversrc" : "tcpclientsink");
  GstElement* element = gst_element_factory_make(factory, listener ? "server" : "sink");
  if (!element) {
    GST_ELEMENT_ERROR(
        self, CORE, MISSING_PLUGIN,
        ("%s is missing: transport=%s needs %s", factory, srt ? "srt" : "tcp",
         srt ? "the srt plugin of gst-plugins-bad" : "the tcp plugin of gst-plugins-base"),
        (nullptr));
    return nullptr;
  }
  gst_bin_add(GST_BIN(self), element);
  *made = true;
  return element;
}

bool configure_transport(GstElement* self, GstElement* transport, const LinkSettings& settings,
                         bool listener) {
  if (settings.transport == TI_LINK_TRANSPORT_TCP) {
    g_object_set(transport, "host", settings.host.c_str(), "port", settings.port, nullptr);
    return true;
  }
  try {
    configure_srt(self, transport, settings, listener);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_AUTHORIZED, ("%s", e.what()), (nullptr));
    return false;
  }
  return true;
}

void configure_srt(GstElement* self, GstElement* srt, const LinkSettings& settings, bool listener) {
  static std::atomic<bool> category_made{false};
  if (!category_made.exchange(true))
    GST_DEBUG_CATEGORY_INIT(ti_cluster_link_debug, "ticlusterlink", 0, "Cluster link transport");
  // SRT's live mode (its file mode does not work in GStreamer 1.22's srtsink: it loops on its
  // first write) without its too-late packet drop: every byte delivered, in order, lost packets
  // retransmitted however late, and a full receiver holding the sender back. With the drop (SRT's
  // default) a packet later than the latency is lost for good, which a zlib frame cannot be.
  const std::string uri =
      "srt://" + settings.host + ":" + std::to_string(settings.port) + "?tlpktdrop=0";
  g_object_set(srt, "uri", uri.c_str(), nullptr);
  if (listener) {
    // The listener binds to localaddress:localport, which srt:// with a host leaves unset.
    gst_util_set_object_arg(G_OBJECT(srt), "mode", "listener");
    g_object_set(srt, "localaddress", settings.host.c_str(), "localport", guint(settings.port),
                 nullptr);
  } else {
    gst_util_set_object_arg(G_OBJECT(srt), "mode", "caller");
    // A caller that reconnected by itself would continue the GDP stream in the middle on a new
    // connection; the sender fails instead, and is started again as a whole.
    g_object_set(srt, "auto-reconnect", FALSE, nullptr);
  }
  if (settings.passphrase_file.empty()) {
    GST_WARNING_OBJECT(self, "SRT link to %s:%d without encryption (insecure=true)",
                       settings.host.c_str(), settings.port);
    gst_util_set_object_arg(G_OBJECT(srt), "pbkeylen", "0");
    return;
  }
  keep_srt_log_free_of_the_passphrase(self);
  std::string phrase = ti::secure::read_passphrase_file(settings.passphrase_file);
  g_object_set(srt, "passphrase", phrase.c_str(), nullptr);
  explicit_bzero(phrase.data(), phrase.size());
  gst_util_set_object_arg(G_OBJECT(srt), "pbkeylen", std::to_string(settings.key_length).c_str());
  GST_INFO_OBJECT(self, "SRT link %s:%d encrypted with the passphrase of %s (AES-%u)",
                  settings.host.c_str(), settings.port, settings.passphrase_file.c_str(),
                  settings.key_length * 8);
}

namespace {
constexpr const char* kLinkEndName = "ti-cluster-link-end";
}

GstEvent* link_end_event() {
  return gst_event_new_custom(GST_EVENT_CUSTOM_DOWNSTREAM, gst_structure_new_empty(kLinkEndName));
}

bool is_link_end_event(GstEvent* event) {
  // By its name only: GDP codes an event's type in 16 bits, which a custom event's type does
  // not fit (gdpdepay gives it as an unknown type), while its structure arrives whole.
  return gst_event_has_name(event, kLinkEndName);
}

std::string socket_address_text(GSocketAddress* address) {
  if (!address || !G_IS_INET_SOCKET_ADDRESS(address))
    return "an unknown address";
  GInetSocketAddress* inet = G_INET_SOCKET_ADDRESS(address);
  g_autofree gchar* host = g_inet_address_to_string(g_inet_socket_address_get_address(inet));
  return std::string(host) + ":" + std::to_string(g_inet_socket_address_get_port(inet));
}

}  // namespace ti::plugin
