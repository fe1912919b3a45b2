// What the two ends of the cluster link (ticlusterlinksrc, ticlusterlinksink) share: their
// transport settings and properties, the checks of those settings at the start, and the set-up of
// an SRT child (srtsrc or srtsink) from them, with the passphrase read from its file
// (lib/secure/master_key.h) and wiped once the child has it.
// Thread-safety: the settings are guarded by the element's object lock; the functions are called
// from a state change, with a copy of them.
#pragma once

#include <gio/gio.h>
#include <gst/gst.h>

#include <string>

#include "param_flags.h"
#include "property_table.h"
#include "ti-enums.h"
#include "tilinkenums.h"

namespace ti::plugin {

inline constexpr const char* kLinkDefaultHost = "127.0.0.1";
inline constexpr int kLinkDefaultPort = 4953;
inline constexpr guint kLinkDefaultKeyLength = 16;

struct LinkSettings {
  std::string host = kLinkDefaultHost;
  int port = kLinkDefaultPort;
  TiLinkTransport transport = TI_LINK_TRANSPORT_TCP;
  std::string passphrase_file;               // a path; the passphrase itself is never kept
  bool insecure = false;                     // transport=srt without a passphrase
  guint key_length = kLinkDefaultKeyLength;  // SRT's pbkeylen, bytes of the AES key
};

// The problem with `settings` before a start, in words a user can act on ("" when none): a
// passphrase file with transport=tcp, srt without a passphrase file and without insecure=true, a
// key length that is not 16, 24 or 32, srt with port 0.
std::string link_settings_problem(const LinkSettings& settings);

// The checks before a link element starts: its GDP element `gdp` exists (else a
// missing-plugin error naming `gdp_factory`) and `settings` go together (else a settings error
// saying why). False, with the error posted on `self`, when not.
bool check_link_start(GstElement* self, GstElement* gdp, const char* gdp_factory,
                      const LinkSettings& settings);

// The transport's element of a link element `self` (a bin): `current` when it is of
// settings.transport, else a new one named `name` (tcpserversrc or srtsrc when `listener`,
// tcpclientsink or srtsink otherwise) added to the bin in place of `current` (removed). Null,
// with a missing-plugin error posted, when GStreamer lacks it; `made` says whether it is new.
GstElement* transport_element(GstElement* self, GstElement* current, TiLinkTransport current_kind,
                              const LinkSettings& settings, bool listener, bool* made);

// Sets host and port on a TCP element, or sets up an SRT one (configure_srt). False, with the
// error posted on `self`, when the passphrase file is refused.
bool configure_transport(GstElement* self, GstElement* transport, const LinkSettings& settings,
                         bool listener);

// Sets up `srt` (srtsrc as listener on host:port when `listener`, else srtsink as caller to
// host:port) for the cluster link: SRT's file mode (reliable, in order, nothing dropped), no
// reconnection of a caller mid-stream, and the passphrase of settings.passphrase_file (read with
// ti::secure::read_passphrase_file, wiped after the property is set) with the key length, or no
// encryption when there is no file (insecure). Throws core::Error naming the file when it is
// refused. Holds GStreamer's "srtobject" debug category at INFO at most, because at DEBUG it
// writes the passphrase into the log (GStreamer 1.22), and says so once on `self`'s category.
void configure_srt(GstElement* self, GstElement* srt, const LinkSettings& settings, bool listener);

// The mark a sender puts after its stream's last frame over SRT (a custom downstream event, which
// gdppay carries; the receiver takes it as the end of the stream and closes the connection).
GstEvent* link_end_event();
bool is_link_end_event(GstEvent* event);

// "127.0.0.1:5100" for a GInetSocketAddress, "an unknown address" otherwise.
std::string socket_address_text(GSocketAddress* address);

// Installs host, port, transport, passphrase-file, insecure and key-length on `klass`, stored in
// `impl.settings.*link` (a LinkSettings). `port_doc` and `host_doc` say what they are at this
// end of the link.
template <class Impl, class Settings>
void add_link_properties(PropertyTable<Impl>& table, GObjectClass* klass,
                         LinkSettings Settings::*link, const char* host_doc, const char* port_doc) {
  table.add(klass, g_param_spec_string("host", "Host", host_doc, kLinkDefaultHost, kReadyOnly),
            link, &LinkSettings::host);
  table.add(klass,
            g_param_spec_int("port", "Port", port_doc, 0, 65535, kLinkDefaultPort, kReadyOnly),
            link, &LinkSettings::port);
  table.add(klass,
            g_param_spec_enum("transport", "Transport",
                              "tcp: plain TCP (the capture room's own network); srt: SRT over UDP, "
                              "encrypted with the passphrase of passphrase-file (for a link that "
                              "leaves the room)",
                              TI_TYPE_LINK_TRANSPORT, TI_LINK_TRANSPORT_TCP, kReadyOnly),
            link, &LinkSettings::transport);
  table.add(klass,
            g_param_spec_string(
                "passphrase-file", "Passphrase file",
                "With transport=srt: the file holding the link's passphrase (10 to 79 "
                "characters on its first line that is not a comment), readable by its owner "
                "only; the same at both ends. Read at the start; the passphrase is never a "
                "property, never logged",
                nullptr, kReadyOnly),
            link, &LinkSettings::passphrase_file);
  table.add(klass,
            g_param_spec_boolean("insecure", "Insecure",
                                 "With transport=srt: allow the link without a passphrase file "
                                 "(not encrypted); without it, srt needs passphrase-file",
                                 false, kReadyOnly),
            link, &LinkSettings::insecure);
  table.add(klass,
            g_param_spec_uint("key-length", "Key length",
                              "With transport=srt and a passphrase: bytes of the AES key SRT "
                              "derives from it (SRT's pbkeylen: 16, 24 or 32)",
                              16, 32, kLinkDefaultKeyLength, kReadyOnly),
            link, &LinkSettings::key_length);
}

}  // namespace ti::plugin
