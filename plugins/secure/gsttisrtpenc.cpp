/**
 * SECTION:element-tisrtpenc
 * @title: tisrtpenc
 *
 * Protects every RTP and RTCP packet of a site link with SRTP and SRTCP (RFC 3711; AES-GCM,
 * RFC 7714): encrypted, and authenticated so that #tisrtpdec at the other site drops whatever it
 * did not send. One master key, read from #tisrtpenc:key-file, serves every SSRC (the stream, its
 * retransmissions, the RTCP reports). RTP and RTCP are told apart by packet type (RFC 5761), so
 * one element protects either or both; the caps go from application/x-rtp to application/x-srtp
 * and from application/x-rtcp to application/x-srtcp.
 *
 * The key file holds the master key and salt in base64 and must be readable by its owner only;
 * the element refuses to start otherwise, naming the file and the problem (docs/security.md).
 *
 * Key roll-over: setting #tisrtpenc:key-file, or the #tisrtpenc::reload-key action signal, reads
 * a key file again. A new key is sent with from #tisrtpenc:rekey-delay milliseconds after it was
 * read, so that a receiver given the same file within that time (it accepts the new key at
 * once, beside the old one) loses no packet. The SRTP sequence continues; statistics in
 * #tisrtpenc:stats.
 *
 * ## Example launch line
 *
 * A recorded session (the coded frames a site recorded with TI_RECORD) sent again, RTP and RTCP
 * protected with the key in site.key (made with
 * `(umask 077; head -c 30 /dev/urandom | base64 > site.key)`):
 * |[
 * gst-launch-1.0 rtpbin name=rb rtp-profile=avpf \
 *   filesrc location=session.gdp ! gdpdepay ! rtptiskelpay ! rb.send_rtp_sink_0 \
 *   rb.send_rtp_src_0 ! tisrtpenc key-file=site.key ! udpsink host=127.0.0.1 port=5000 \
 *   rb.send_rtcp_src_0 ! tisrtpenc key-file=site.key ! udpsink host=127.0.0.1 port=5001 \
 *     sync=false async=false
 * ]|
 *
 * pipelines/site-sender.sh uses it with TI_KEY_FILE.
 *
 * See also: #tisrtpdec, #rtptiskelpay
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "element_class.h"
#include "elements.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
#include "secure/srtp_session.h"
#include "srtp_key.h"
#include "ti-enums.h"

GST_DEBUG_CATEGORY_STATIC(ti_srtp_enc_debug);
#define GST_CAT_DEFAULT ti_srtp_enc_debug

#define TI_TYPE_SRTP_ENC (ti_srtp_enc_get_type())
G_DECLARE_FINAL_TYPE(TiSrtpEnc, ti_srtp_enc, TI, SRTP_ENC, GstBaseTransform)

namespace {

struct Settings : ti::plugin::SrtpKeySettings {
  guint rekey_delay_ms = 5000;
};

struct Pending {
  ti::secure::MasterKey key;
  std::uint64_t use_at_ns = 0;
};

struct Stats {
  guint64 rtp = 0;
  guint64 rtcp = 0;
  guint64 keys_read = 0;
  guint64 rekeys = 0;
};

struct Impl {
  Settings settings;               // guarded by the object lock
  std::optional<Pending> pending;  // guarded by the object lock
  // The key sent with, and those before it, guarded by the object lock: a key file read again
  // with the key in use changes nothing, and one with a key used before is refused (a new
  // session under it would use its keystream twice).
  ti::secure::MasterKey current;
  std::vector<ti::secure::MasterKey> used;
  Stats stats;                                     // guarded by the object lock
  std::unique_ptr<ti::secure::SrtpSender> sender;  // the streaming thread's, made in start
};

ti::plugin::PropertyTable<Impl> properties;

std::uint64_t now_ns() {
  return std::uint64_t(g_get_monotonic_time()) * GST_USECOND;
}

}  // namespace

struct _TiSrtpEnc {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiSrtpEnc, ti_srtp_enc, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tisrtpenc, "tisrtpenc", GST_RANK_NONE, TI_TYPE_SRTP_ENC)

static gboolean ti_srtp_enc_start(GstBaseTransform* trans) {
  auto* self = TI_SRTP_ENC(trans);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  const auto key = ti::plugin::read_srtp_key(GST_ELEMENT(self), s.key_file, s.suite, true);
  if (!key)
    return FALSE;
  try {
    self->impl->sender =
        std::make_unique<ti::secure::SrtpSender>(ti::plugin::srtp_suite(s.suite), *key);
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, SETTINGS, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  const ti::gst::ObjectLock lock(self);
  self->impl->current = *key;
  self->impl->stats = {};
  self->impl->stats.keys_read = 1;
  self->impl->pending.reset();
  self->impl->settings.reread = false;
  self->impl->settings.streaming = true;
  return TRUE;
}

static gboolean ti_srtp_enc_stop(GstBaseTransform* trans) {
  ti::gst::with_lock(trans, [&] { TI_SRTP_ENC(trans)->impl->settings.streaming = false; });
  TI_SRTP_ENC(trans)->impl->sender.reset();
  return TRUE;
}

// Reads the key file again; its key is sent with from rekey-delay on.
static gboolean ti_srtp_enc_reload_key(GstElement* element) {
  auto* self = TI_SRTP_ENC(element);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  auto key = ti::plugin::read_srtp_key(element, s.key_file, s.suite, false);
  if (!key)
    return FALSE;
  bool used_before = false;
  {
    const ti::gst::ObjectLock lock(self);
    Impl& impl = *self->impl;
    impl.stats.keys_read++;
    if (impl.current == *key) {  // back to the key in use: no roll-over after all
      GST_INFO_OBJECT(self, "%s holds the key in use", s.key_file.c_str());
      impl.pending.reset();
      return TRUE;
    }
    if (impl.pending && impl.pending->key == *key)
      return TRUE;
    for (const ti::secure::MasterKey& k : impl.used)
      used_before = used_before || k == *key;
    if (!used_before)
      impl.pending = Pending{std::move(*key), now_ns() + s.rekey_delay_ms * GST_MSECOND};
  }
  if (used_before) {  // posted without the lock, which posting takes
    GST_ELEMENT_WARNING(self, RESOURCE, SETTINGS,
                        ("%s holds a key sent with before; a key is used once "
                         "(docs/security.md): the key in use stays",
                         s.key_file.c_str()),
                        (nullptr));
    return FALSE;
  }
  GST_INFO_OBJECT(self, "a new key from %s, sent with in %u ms", s.key_file.c_str(),
                  s.rekey_delay_ms);
  return TRUE;
}

// The key to switch to now, if one is due; a key-file set while streaming is read first.
static std::optional<ti::secure::MasterKey> due_key(TiSrtpEnc* self) {
  if (ti::plugin::take_reread(self, self->impl->settings))
    ti_srtp_enc_reload_key(GST_ELEMENT(self));
  const ti::gst::ObjectLock lock(self);
  auto& pending = self->impl->pending;
  if (!pending || now_ns() < pending->use_at_ns)
    return std::nullopt;
  std::optional<ti::secure::MasterKey> key = std::move(pending->key);
  pending.reset();
  self->impl->used.push_back(std::move(self->impl->current));
  self->impl->current = *key;
  return key;
}

static GstFlowReturn ti_srtp_enc_transform(GstBaseTransform* trans, GstBuffer* in, GstBuffer* out) {
  auto* self = TI_SRTP_ENC(trans);
  Impl& impl = *self->impl;
  if (auto key = due_key(self)) {
    try {
      impl.sender->rekey(*key);
      ti::gst::with_lock(self, [&] { impl.stats.rekeys++; });
      GST_ELEMENT_INFO(self, RESOURCE, SETTINGS, ("Sending with the new key"), (nullptr));
    } catch (const ti::core::Error& e) {  // refused: the stream goes on under the key in use
      GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS, ("%s; the key in use stays", e.what()),
                          (nullptr));
    }
  }
  const ti::gst::ScopedBufferMap source(in);
  const ti::gst::ScopedBufferMap target(out, GST_MAP_WRITE);
  if (!source.ok() || !target.ok()) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot map a packet"), (nullptr));
    return GST_FLOW_ERROR;
  }
  const auto bytes = source.bytes();
  std::copy(bytes.begin(), bytes.end(), target.data());
  std::size_t size = 0;
  try {
    size = impl.sender->protect(target.data(), bytes.size());
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("%s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  const bool rtcp = ti::secure::is_rtcp(bytes);
  ti::gst::with_lock(self, [&] { (rtcp ? impl.stats.rtcp : impl.stats.rtp)++; });
  gst_buffer_set_size(out, gssize(size));
  return GST_FLOW_OK;
}

static gboolean ti_srtp_enc_transform_size(GstBaseTransform*, GstPadDirection direction, GstCaps*,
                                           gsize size, GstCaps*, gsize* othersize) {
  *othersize = direction == GST_PAD_SINK ? size + ti::secure::kSrtpMaxOverhead : size;
  return TRUE;
}

static GstCaps* ti_srtp_enc_transform_caps(GstBaseTransform*, GstPadDirection direction,
                                           GstCaps* caps, GstCaps* filter) {
  return ti::plugin::srtp_caps_as(caps, direction == GST_PAD_SINK, filter);
}

static void add_settings(GObjectClass* gobject_class) {
  ti::plugin::add_key_properties(
      properties, gobject_class,
      "The file with the SRTP master key and salt (base64, readable by its owner only); set while "
      "playing, it is read again for a roll-over",
      "The SRTP protection suite (the receiver's must be the same)");
  properties.add(gobject_class,
                 g_param_spec_uint("rekey-delay", "Rekey delay",
                                   "Milliseconds from reading a new key to sending with it: the "
                                   "time the receivers have to read it too",
                                   0, 600000, 5000, ti::plugin::kPlaying),
                 &Settings::rekey_delay_ms);
}

static void ti_srtp_enc_class_init(TiSrtpEncClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiSrtpEnc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiSrtpEnc, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiSrtpEnc, &ti_srtp_enc_parent_class>;
  trans_class->start = ti_srtp_enc_start;
  trans_class->stop = ti_srtp_enc_stop;
  trans_class->transform = ti_srtp_enc_transform;
  trans_class->transform_size = ti_srtp_enc_transform_size;
  trans_class->transform_caps = ti_srtp_enc_transform_caps;

  add_settings(gobject_class);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: rtp and rtcp (packets protected), "
                         "keys-read (key files read), rekeys (times a new key came into use)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& t = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-srtpenc-stats")
                                      .set("rtp", t.rtp)
                                      .set("rtcp", t.rtcp)
                                      .set("keys-read", t.keys_read)
                                      .set("rekeys", t.rekeys)
                                      .take());
      });
  /**
   * tisrtpenc::reload-key:
   *
   * Action signal: reads #tisrtpenc:key-file again; its key is sent with from
   * #tisrtpenc:rekey-delay on. Returns FALSE, with a warning naming the problem, when the file
   * cannot be read (the key in use stays).
   */
  ti::plugin::add_reload_key_signal(gobject_class, ti_srtp_enc_reload_key);

  ti::plugin::add_sink_and_src(element_class, ti::plugin::kClearCaps, ti::plugin::kSecureCaps);
  ti::plugin::set_metadata(element_class, "SRTP and SRTCP protection", "Filter/Network/SRTP",
                           "Encrypts and authenticates RTP and RTCP packets with SRTP, the key "
                           "from a key file (docs/security.md)");
  GST_DEBUG_CATEGORY_INIT(ti_srtp_enc_debug, "tisrtpenc", 0, "SRTP and SRTCP protection");
}

static void ti_srtp_enc_init(TiSrtpEnc* self) {
  self->impl = new Impl();
}
