// What tisrtpenc and tisrtpdec share: their key settings, reading the key file with the error or
// warning an element posts, the caps of one side as the other's, and the reload-key signal.
// Thread-safety: read_srtp_key posts messages, so it is called without the object lock.
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <optional>
#include <string>

#include "core/error.h"
#include "gst/object_lock.h"
#include "param_flags.h"
#include "property_table.h"
#include "secure/master_key.h"
#include "ti-enums.h"
#include "tisecureenums.h"

namespace ti::plugin {

struct SrtpKeySettings {
  std::string key_file;
  TiSrtpSuite suite = TI_SRTP_SUITE_AES_CM_128_HMAC_SHA1_80;
  bool streaming = false;  // between start and stop
  bool reread = false;     // key-file was set while streaming: read it at the next packet
};

// Installs "key-file" and "suite" on `klass`, stored in `impl.settings` (an SrtpKeySettings):
// key-file set while streaming marks the file to be read again.
template <class Impl>
void add_key_properties(PropertyTable<Impl>& table, GObjectClass* klass, const char* key_file_blurb,
                        const char* suite_blurb) {
  table.add(
      klass, g_param_spec_string("key-file", "Key file", key_file_blurb, nullptr, kPlaying),
      [](Impl& impl, const GValue* v) {
        impl.settings.key_file = g_value_get_string(v) ? g_value_get_string(v) : "";
        impl.settings.reread = impl.settings.streaming;
      },
      [](const Impl& impl, GValue* v) {
        g_value_set_string(
            v, impl.settings.key_file.empty() ? nullptr : impl.settings.key_file.c_str());
      });
  table.add(
      klass,
      g_param_spec_enum("suite", "Suite", suite_blurb, ti_srtp_suite_get_type(),
                        TI_SRTP_SUITE_AES_CM_128_HMAC_SHA1_80, kReadyOnly),
      [](Impl& impl, const GValue* v) { impl.settings.suite = TiSrtpSuite(g_value_get_enum(v)); },
      [](const Impl& impl, GValue* v) { g_value_set_enum(v, impl.settings.suite); });
}

// Whether key-file was set while streaming (and so is to be read now), the mark taken under
// `element`'s lock.
inline bool take_reread(gpointer element, SrtpKeySettings& settings) {
  const ti::gst::ObjectLock lock(element);
  const bool reread = settings.reread;
  settings.reread = false;
  return reread;
}

inline ti::secure::SrtpSuite srtp_suite(TiSrtpSuite s) {
  return ti::secure::SrtpSuite(int(s));
}

// The key in `path` for `suite`. On failure posts an error (`fatal`: the element cannot start)
// or a warning (a reload: the element keeps its key), naming the file and the problem.
inline std::optional<ti::secure::MasterKey> read_srtp_key(GstElement* element,
                                                          const std::string& path,
                                                          TiSrtpSuite suite, bool fatal) {
  if (path.empty()) {
    GST_ELEMENT_ERROR(element, RESOURCE, NOT_FOUND,
                      ("No key-file: an SRTP element needs a key file (docs/security.md)"),
                      (nullptr));
    return std::nullopt;
  }
  try {
    return ti::secure::read_key_file(path, srtp_suite(suite));
  } catch (const ti::core::Error& e) {
    if (fatal)
      GST_ELEMENT_ERROR(element, RESOURCE, OPEN_READ, ("%s", e.what()), (nullptr));
    else
      GST_ELEMENT_WARNING(element, RESOURCE, OPEN_READ, ("%s; the key in use stays", e.what()),
                          (nullptr));
    return std::nullopt;
  }
}

// Caps of application/x-<from> as application/x-<to> ("rtp" <-> "srtp", "rtcp" <-> "srtcp"),
// every field kept: the transform_caps of both elements.
inline GstCaps* srtp_caps_as(GstCaps* caps, bool to_secure, GstCaps* filter) {
  GstCaps* out = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    GstStructure* s = gst_structure_copy(gst_caps_get_structure(caps, i));
    const std::string name = gst_structure_get_name(s);
    const bool rtcp = name.find("rtcp") != std::string::npos;
    gst_structure_set_name(s, to_secure ? (rtcp ? "application/x-srtcp" : "application/x-srtp")
                                        : (rtcp ? "application/x-rtcp" : "application/x-rtp"));
    gst_caps_append_structure(out, s);
  }
  if (filter) {
    GstCaps* both = gst_caps_intersect_full(filter, out, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref(out);
    out = both;
  }
  return out;
}

// The class handler type of the "reload-key" action signal: reads the key file again.
using ReloadKeyHandler = gboolean (*)(GstElement*);

// Installs "reload-key" on `klass`.
inline void add_reload_key_signal(GObjectClass* klass, ReloadKeyHandler handler) {
  g_signal_new_class_handler("reload-key", G_TYPE_FROM_CLASS(klass),
                             (GSignalFlags)(G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
                             G_CALLBACK(handler), nullptr, nullptr, nullptr, G_TYPE_BOOLEAN, 0);
}

inline constexpr const char* kSecureCaps = "application/x-srtp; application/x-srtcp";
inline constexpr const char* kClearCaps = "application/x-rtp; application/x-rtcp";

}  // namespace ti::plugin
