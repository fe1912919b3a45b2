/**
 * SECTION:element-tisrtpdec
 * @title: tisrtpdec
 *
 * The receiving end of #tisrtpenc: lets through only SRTP and SRTCP packets (RFC 3711; AES-GCM,
 * RFC 7714) that authenticate under the master key in #tisrtpdec:key-file and are not replays,
 * decrypted; the caps go from application/x-srtp to application/x-rtp and from
 * application/x-srtcp to application/x-rtcp. Placed right after udpsrc, before anything keeps
 * state about a packet, it keeps anyone without the key out of the stream: a forged key frame
 * is never decoded.
 *
 * Every dropped packet is counted in #tisrtpdec:stats by kind: malformed (nothing to
 * authenticate), unknown-sender (fails authentication, from an SSRC that never authenticated:
 * a sender without the key, or sending in the clear), forged (fails authentication under the
 * SSRC of a real sender: a packet altered or injected into its stream), replayed (authentic,
 * but received before, or older than #tisrtpdec:replay-window packets). Each kind posts at most
 * one warning a second, with how many packets it stands for. A new sender (its first packet to
 * authenticate) and a roll-over to a new key post info messages.
 *
 * Key roll-over: setting #tisrtpdec:key-file, or the #tisrtpdec::reload-key action signal, reads
 * a key file again; its key is accepted at once beside the old one, which is forgotten
 * #tisrtpdec:key-grace milliseconds after the first packet under the new key (packets still on
 * the way under the old one pass until then). No packet is lost when the sender switches later
 * (#tisrtpenc:rekey-delay). The key file must be readable by its owner only (docs/security.md).
 *
 * ## Example launch line
 *
 * A site receiver's RTP and RTCP, with the key in site.key:
 * |[
 * gst-launch-1.0 rtpsession name=s \
 *   udpsrc port=5000 caps="application/x-srtp, media=application, clock-rate=90000, \
 *     encoding-name=X-TI-SKEL, payload=96" ! tisrtpdec key-file=site.key ! \
 *     rtptiskelguard ! s.recv_rtp_sink \
 *   s.recv_rtp_src ! rtpjitterbuffer ! rtptiskeldepay ! tiskeldec max-errors=-1 ! fakesink \
 *   udpsrc port=5001 caps=application/x-srtcp ! tisrtpdec key-file=site.key ! \
 *     rtptiskelrtcpguard ! s.recv_rtcp_sink
 * ]|
 *
 * pipelines/site-receiver.sh uses it with TI_KEY_FILE.
 *
 * See also: #tisrtpenc, #rtptiskelguard
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <memory>
#include <optional>
#include <string>

#include "core/rate_limit.h"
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

GST_DEBUG_CATEGORY_STATIC(ti_srtp_dec_debug);
#define GST_CAT_DEFAULT ti_srtp_dec_debug

#define TI_TYPE_SRTP_DEC (ti_srtp_dec_get_type())
G_DECLARE_FINAL_TYPE(TiSrtpDec, ti_srtp_dec, TI, SRTP_DEC, GstBaseTransform)

namespace {

struct Settings : ti::plugin::SrtpKeySettings {
  guint key_grace_ms = 2000;
  guint replay_window = 1024;
};

struct Impl {
  Settings settings;                                           // guarded by the object lock
  std::optional<ti::secure::MasterKey> pending;                // guarded by the object lock
  ti::secure::SrtpReceiverStats stats;                         // guarded by the object lock
  guint64 keys_read = 0;                                       // guarded by the object lock
  std::unique_ptr<ti::secure::SrtpReceiver> receiver;          // the streaming thread's
  ti::core::RateLimiter<ti::secure::kSrtpDropKinds> warnings;  // the streaming thread's
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiSrtpDec {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiSrtpDec, ti_srtp_dec, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tisrtpdec, "tisrtpdec", GST_RANK_NONE, TI_TYPE_SRTP_DEC)

static gboolean ti_srtp_dec_start(GstBaseTransform* trans) {
  auto* self = TI_SRTP_DEC(trans);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  const auto key = ti::plugin::read_srtp_key(GST_ELEMENT(self), s.key_file, s.suite, true);
  if (!key)
    return FALSE;
  try {
    self->impl->receiver = std::make_unique<ti::secure::SrtpReceiver>(
        ti::plugin::srtp_suite(s.suite), *key, std::uint64_t(s.key_grace_ms) * GST_MSECOND,
        s.replay_window);
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, SETTINGS, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  self->impl->warnings.reset();
  const ti::gst::ObjectLock lock(self);
  self->impl->stats = self->impl->receiver->stats();
  self->impl->keys_read = 1;
  self->impl->pending.reset();
  self->impl->settings.reread = false;
  self->impl->settings.streaming = true;
  return TRUE;
}

static gboolean ti_srtp_dec_stop(GstBaseTransform* trans) {
  ti::gst::with_lock(trans, [&] { TI_SRTP_DEC(trans)->impl->settings.streaming = false; });
  TI_SRTP_DEC(trans)->impl->receiver.reset();
  return TRUE;
}

// Reads the key file again; its key is accepted from the next packet on.
static gboolean ti_srtp_dec_reload_key(GstElement* element) {
  auto* self = TI_SRTP_DEC(element);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  auto key = ti::plugin::read_srtp_key(element, s.key_file, s.suite, false);
  if (!key)
    return FALSE;
  const ti::gst::ObjectLock lock(self);
  self->impl->pending = std::move(*key);
  self->impl->keys_read++;
  return TRUE;
}

// A key read since the last packet, to accept beside the one in use.
static void take_new_key(TiSrtpDec* self) {
  if (ti::plugin::take_reread(self, self->impl->settings))
    ti_srtp_dec_reload_key(GST_ELEMENT(self));
  std::optional<ti::secure::MasterKey> key;
  ti::gst::with_lock(self, [&] { key.swap(self->impl->pending); });
  if (!key)
    return;
  try {
    if (self->impl->receiver->add_key(*key))
      GST_INFO_OBJECT(self, "a new key accepted beside the one in use");
  } catch (const ti::core::Error& e) {
    GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS, ("%s; the key in use stays", e.what()), (nullptr));
  }
}

static void report(TiSrtpDec* self, const ti::secure::SrtpVerdict& v, std::uint64_t now_ns) {
  if (v.drop) {
    std::uint64_t packets = 0;
    if (self->impl->warnings.event(std::size_t(*v.drop), now_ns, packets))
      GST_ELEMENT_WARNING(
          self, STREAM, DECRYPT,
          ("Dropped %" G_GUINT64_FORMAT " %s packet(s) (%s) since the last "
           "warning of this kind; the last of SSRC %u",
           packets, v.rtcp ? "SRTCP" : "SRTP", ti::secure::drop_name(*v.drop), v.ssrc),
          (nullptr));
    return;
  }
  if (v.new_sender)
    GST_ELEMENT_INFO(self, STREAM, DECRYPT,
                     ("Authenticated %s from SSRC %u", v.rtcp ? "SRTCP" : "SRTP", v.ssrc),
                     (nullptr));
  if (v.rollover)
    GST_ELEMENT_INFO(self, STREAM, DECRYPT,
                     ("SSRC %u sends with the new key; the old one goes in %u ms", v.ssrc,
                      ti::gst::with_lock(self, [&] { return self->impl->settings.key_grace_ms; })),
                     (nullptr));
}

static GstFlowReturn ti_srtp_dec_transform_ip(GstBaseTransform* trans, GstBuffer* buffer) {
  auto* self = TI_SRTP_DEC(trans);
  Impl& impl = *self->impl;
  take_new_key(self);
  const std::uint64_t now_ns = std::uint64_t(g_get_monotonic_time()) * GST_USECOND;
  ti::secure::SrtpVerdict v;
  {
    const ti::gst::ScopedBufferMap map(buffer, GST_MAP_READWRITE);
    if (!map.ok()) {
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot map a packet"), (nullptr));
      return GST_FLOW_ERROR;
    }
    v = impl.receiver->unprotect({map.data(), map.size()}, now_ns);
  }
  ti::gst::with_lock(self, [&] { impl.stats = impl.receiver->stats(); });
  report(self, v, now_ns);
  if (v.drop) {
    GST_LOG_OBJECT(self, "dropped (%s), SSRC %u", ti::secure::drop_name(*v.drop), v.ssrc);
    return GST_BASE_TRANSFORM_FLOW_DROPPED;
  }
  gst_buffer_set_size(buffer, gssize(v.size));
  return GST_FLOW_OK;
}

static GstCaps* ti_srtp_dec_transform_caps(GstBaseTransform*, GstPadDirection direction,
                                           GstCaps* caps, GstCaps* filter) {
  return ti::plugin::srtp_caps_as(caps, direction == GST_PAD_SRC, filter);
}

static void add_settings(GObjectClass* gobject_class) {
  using ti::plugin::kReadyOnly;
  ti::plugin::add_key_properties(
      properties, gobject_class,
      "The file with the SRTP master key and salt (base64, readable by its owner only); set while "
      "playing, its key is accepted beside the old one",
      "The SRTP protection suite (the sender's must be the same)");
  properties.add(gobject_class,
                 g_param_spec_uint("key-grace", "Key grace",
                                   "Milliseconds the old key is still accepted after the first "
                                   "packet under a new one",
                                   0, 600000, 2000, kReadyOnly),
                 &Settings::key_grace_ms);
  properties.add(gobject_class,
                 g_param_spec_uint("replay-window", "Replay window",
                                   "Packets back, per sender, within which a copy is recognised; "
                                   "older packets are dropped as replays",
                                   64, 32767, 1024, kReadyOnly),
                 &Settings::replay_window);
}

static void ti_srtp_dec_class_init(TiSrtpDecClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiSrtpDec, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiSrtpDec, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiSrtpDec, &ti_srtp_dec_parent_class>;
  trans_class->start = ti_srtp_dec_start;
  trans_class->stop = ti_srtp_dec_stop;
  trans_class->transform_ip = ti_srtp_dec_transform_ip;
  trans_class->transform_caps = ti_srtp_dec_transform_caps;

  add_settings(gobject_class);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: packets, passed, malformed, "
                         "unknown-sender, forged, replayed (packets dropped, by kind), senders "
                         "(SSRCs authenticated), keys-read, keys-accepted (now: 1, or 2 in a "
                         "roll-over), rollovers",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const ti::secure::SrtpReceiverStats& t = impl.stats;
        ti::gst::StructureBuilder b("application/x-ti-srtpdec-stats");
        b.set("packets", guint64(t.packets)).set("passed", guint64(t.passed));
        for (std::size_t k = 0; k < ti::secure::kSrtpDropKinds; ++k)
          b.set(ti::secure::drop_name(ti::secure::SrtpDrop(k)), guint64(t.dropped[k]));
        b.set("senders", guint64(t.senders))
            .set("keys-read", impl.keys_read)
            .set("keys-accepted", guint64(t.keys_accepted))
            .set("rollovers", guint64(t.rollovers));
        g_value_take_boxed(value, b.take());
      });
  /**
   * tisrtpdec::reload-key:
   *
   * Action signal: reads #tisrtpdec:key-file again; its key is accepted beside the one in use
   * from the next packet on. Returns FALSE, with a warning naming the problem, when the file
   * cannot be read (the key in use stays).
   */
  ti::plugin::add_reload_key_signal(gobject_class, ti_srtp_dec_reload_key);

  ti::plugin::add_sink_and_src(element_class, ti::plugin::kSecureCaps, ti::plugin::kClearCaps);
  ti::plugin::set_metadata(element_class, "SRTP and SRTCP receiver", "Filter/Network/SRTP",
                           "Lets through only RTP and RTCP packets that authenticate under the "
                           "key of a key file and are not replays, decrypted; counts the rest "
                           "(docs/security.md)");
  GST_DEBUG_CATEGORY_INIT(ti_srtp_dec_debug, "tisrtpdec", 0, "SRTP and SRTCP receiver");
}

static void ti_srtp_dec_init(TiSrtpDec* self) {
  self->impl = new Impl();
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
}
