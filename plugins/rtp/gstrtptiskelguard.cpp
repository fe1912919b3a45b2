/**
 * SECTION:element-rtptiskelguard
 * @title: rtptiskelguard
 *
 * Lets in only the RTP packets a site receiver should see, before anything keeps state about
 * them: packets whose RTP header holds together, of the stream's #rtptiskelguard:payload-type
 * with a well-formed X-TI-SKEL payload header, from one sender at a time. Anyone who can reach
 * the receiver's UDP port can send to it; placed between udpsrc and the RTP session, the guard
 * keeps stray and hostile packets from opening sources, pads and jitter buffers.
 *
 * The first SSRC to send #rtptiskelguard:probation packets in sequence is the sender. Another
 * SSRC is taken only after the sender has been silent for #rtptiskelguard:source-timeout
 * milliseconds (a restarted sender comes back with a new SSRC), by the same probation; until then
 * its packets are dropped. What a new sender sends in its probation is held and passes, in order,
 * when it is taken: a stream loses nothing to it. Retransmissions (RFC 4588,
 * #rtptiskelguard:rtx-payload-type) pass only when they repair a packet that the sender's sequence
 * numbers show missing.
 *
 * Every dropped packet is counted in #rtptiskelguard:stats by kind; each kind posts at most one
 * warning a second, with how many packets it stands for. Taking a sender posts an info message.
 * The rules are in lib/rtp/source_guard.h, the figures in docs/reliability.md. The guard does
 * not authenticate: a sender that copies the current SSRC and sequence numbers gets in.
 *
 * ## Example launch line
 *
 * A receiver without RTCP that ignores anything but one X-TI-SKEL sender on port 5000:
 * |[
 * gst-launch-1.0 udpsrc port=5000 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-TI-SKEL, payload=96" ! rtptiskelguard ! \
 *     rtpjitterbuffer ! rtptiskeldepay ! tiskeldec max-errors=-1 ! fakesink
 * ]|
 *
 * pipelines/site-receiver.sh places it before its RTP session.
 *
 * See also: #rtptiskeldepay, #rtpsession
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
#include "rtp/source_guard.h"

GST_DEBUG_CATEGORY_STATIC(ti_rtp_skel_guard_debug);
#define GST_CAT_DEFAULT ti_rtp_skel_guard_debug

#define TI_TYPE_RTP_SKEL_GUARD (ti_rtp_skel_guard_get_type())
G_DECLARE_FINAL_TYPE(TiRtpSkelGuard, ti_rtp_skel_guard, TI, RTP_SKEL_GUARD, GstBaseTransform)

namespace {

struct Settings {
  int payload_type = 96;
  int rtx_payload_type = -1;
  int probation = 3;
  guint source_timeout_ms = 500;
};

struct Unref {
  void operator()(GstBuffer* b) const { gst_buffer_unref(b); }
};
using BufferRef = std::unique_ptr<GstBuffer, Unref>;

struct Impl {
  Settings settings;  // guarded by the object lock
  // Streaming thread, except that `stats` is copied under the object lock.
  std::optional<ti::rtp::SourceGuard> guard;
  ti::rtp::HeldPackets<BufferRef> held{0, 0};
  ti::core::RateLimiter<ti::rtp::kGuardDropKinds> warnings;
  ti::rtp::GuardStats stats;  // guarded by the object lock
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiRtpSkelGuard {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRtpSkelGuard, ti_rtp_skel_guard, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(rtptiskelguard, "rtptiskelguard", GST_RANK_NONE, TI_TYPE_RTP_SKEL_GUARD)

static gboolean ti_rtp_skel_guard_start(GstBaseTransform* trans) {
  auto* self = TI_RTP_SKEL_GUARD(trans);
  ti::rtp::GuardSettings s;
  {
    const ti::gst::ObjectLock lock(self);
    const Settings& p = self->impl->settings;
    s.payload_type = std::uint8_t(p.payload_type);
    s.rtx_payload_type = p.rtx_payload_type;
    s.probation = p.probation;
    s.source_timeout_ns = std::uint64_t(p.source_timeout_ms) * GST_MSECOND;
    self->impl->stats = {};
  }
  self->impl->guard.emplace(s);
  self->impl->held = ti::rtp::HeldPackets<BufferRef>(s.max_candidates, std::size_t(s.probation));
  self->impl->warnings.reset();
  return TRUE;
}

static gboolean ti_rtp_skel_guard_stop(GstBaseTransform* trans) {
  TI_RTP_SKEL_GUARD(trans)->impl->guard.reset();
  TI_RTP_SKEL_GUARD(trans)->impl->held.clear();
  return TRUE;
}

static void warn_dropped(TiRtpSkelGuard* self, const ti::rtp::GuardVerdict& v,
                         std::uint64_t now_ns) {
  std::uint64_t packets = 0;
  if (!self->impl->warnings.event(std::size_t(*v.drop), now_ns, packets))
    return;
  GST_ELEMENT_WARNING(self, STREAM, FAILED,
                      ("Dropped %" G_GUINT64_FORMAT " packet(s) (%s) since the last warning of "
                       "this kind; the last: %s",
                       packets, ti::rtp::drop_name(*v.drop), v.problem.c_str()),
                      (nullptr));
}

static GstFlowReturn ti_rtp_skel_guard_transform_ip(GstBaseTransform* trans, GstBuffer* buffer) {
  auto* self = TI_RTP_SKEL_GUARD(trans);
  Impl& impl = *self->impl;
  const std::uint64_t now_ns = std::uint64_t(g_get_monotonic_time()) * GST_USECOND;
  ti::rtp::GuardVerdict v;
  {
    const ti::gst::ScopedBufferMap map(buffer);
    if (!map.ok()) {
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot read a packet"), (nullptr));
      return GST_FLOW_ERROR;
    }
    v = impl.guard->push(map.bytes(), now_ns);
  }
  {
    const ti::gst::ObjectLock lock(self);
    impl.stats = impl.guard->stats();
  }
  if (v.drop) {
    GST_LOG_OBJECT(self, "dropped (%s): %s", ti::rtp::drop_name(*v.drop), v.problem.c_str());
    warn_dropped(self, v, now_ns);
    return GST_BASE_TRANSFORM_FLOW_DROPPED;
  }
  if (v.held) {
    impl.held.hold(v.ssrc, v.first_held, BufferRef(gst_buffer_ref(buffer)));
    return GST_BASE_TRANSFORM_FLOW_DROPPED;
  }
  if (v.new_sender) {
    GST_ELEMENT_INFO(self, STREAM, FAILED,
                     ("Receiving from SSRC %u (sender %" G_GUINT64_FORMAT ")", v.ssrc,
                      impl.guard->stats().senders),
                     (nullptr));
    // What it sent in its probation goes first, in order.
    for (BufferRef& b : impl.held.release(v.ssrc)) {
      const GstFlowReturn ret = gst_pad_push(GST_BASE_TRANSFORM_SRC_PAD(trans), b.release());
      if (ret != GST_FLOW_OK)
        return ret;
    }
  }
  return GST_FLOW_OK;
}

static void add_settings(GObjectClass* gobject_class) {
  using ti::plugin::kReadyOnly;
  properties.add(gobject_class,
                 g_param_spec_int("payload-type", "Payload type",
                                  "The stream's RTP payload type; packets of others are dropped "
                                  "(except retransmissions)",
                                  0, 127, 96, kReadyOnly),
                 &Settings::payload_type);
  properties.add(gobject_class,
                 g_param_spec_int("rtx-payload-type", "Retransmission payload type",
                                  "The payload type of RFC 4588 retransmissions, which pass when "
                                  "they repair a packet known missing; -1: none expected",
                                  -1, 127, -1, kReadyOnly),
                 &Settings::rtx_payload_type);
  properties.add(gobject_class,
                 g_param_spec_int("probation", "Probation",
                                  "Packets in sequence a new SSRC must send before it is taken "
                                  "as the sender",
                                  1, 1000, 3, kReadyOnly),
                 &Settings::probation);
  properties.add(gobject_class,
                 g_param_spec_uint("source-timeout", "Source timeout",
                                   "Milliseconds of silence of the sender after which another "
                                   "SSRC may be taken",
                                   1, 60000, 500, kReadyOnly),
                 &Settings::source_timeout_ms);
}

static void ti_rtp_skel_guard_class_init(TiRtpSkelGuardClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRtpSkelGuard, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRtpSkelGuard, properties>;
  gobject_class->finalize =
      ti::plugin::finalize_impl<TiRtpSkelGuard, &ti_rtp_skel_guard_parent_class>;
  trans_class->start = ti_rtp_skel_guard_start;
  trans_class->stop = ti_rtp_skel_guard_stop;
  trans_class->transform_ip = ti_rtp_skel_guard_transform_ip;

  add_settings(gobject_class);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: packets, passed, repairs (retransmissions "
                         "passed), not-rtp, payload-type, malformed, other-sender, "
                         "unrequested-repair (packets dropped, by kind), senders (SSRCs taken), "
                         "sender-ssrc (0 before the first)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const ti::rtp::GuardStats& t = impl.stats;
        ti::gst::StructureBuilder b("application/x-ti-rtpskelguard-stats");
        b.set("packets", guint64(t.packets))
            .set("passed", guint64(t.passed))
            .set("repairs", guint64(t.repairs));
        for (std::size_t k = 0; k < ti::rtp::kGuardDropKinds; ++k)
          b.set(ti::rtp::drop_name(ti::rtp::GuardDrop(k)), guint64(t.dropped[k]));
        b.set("senders", guint64(t.senders)).set("sender-ssrc", guint(t.sender_ssrc));
        g_value_take_boxed(value, b.take());
      });

  ti::plugin::add_sink_and_src(element_class, "application/x-rtp", "application/x-rtp");
  ti::plugin::set_metadata(element_class, "RTP X-TI-SKEL receiver guard", "Filter/Network/RTP",
                           "Lets in well-formed X-TI-SKEL packets from one sender at a time, "
                           "dropping and counting the rest (docs/reliability.md)");
  GST_DEBUG_CATEGORY_INIT(ti_rtp_skel_guard_debug, "rtptiskelguard", 0,
                          "X-TI-SKEL RTP receiver guard");
}

static void ti_rtp_skel_guard_init(TiRtpSkelGuard* self) {
  self->impl = new Impl();
  gst_base_transform_set_passthrough(GST_BASE_TRANSFORM(self), TRUE);
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
}
