/**
 * SECTION:element-rtptiskeldepay
 * @title: rtptiskeldepay
 *
 * Rebuilds application/x-ti-skel frames from RTP packets of the X-TI-SKEL payload format.
 *
 * The format is in docs/rtp-payload.md, its rules in lib/rtp/skel_rtp.h. Complete frames go
 * downstream one per buffer (delta frames flagged DELTA_UNIT); config units become config frames
 * flagged HEADER, which tiskeldec checks.
 *
 * On a lost packet (a gap in the sequence numbers; DISCONT alone is not one, since
 * rtpjitterbuffer also sets it on a retransmitted packet that came after all) the partial frame
 * is dropped, and so is a frame whose number shows a frame missing before it; then delta frames
 * are dropped until a key frame is complete, and an upstream force-key-unit event asks for one,
 * again every third of a second of stream time while none comes. Inside an RTP session
 * (rtpsession, or rtpbin) with the AVPF profile and `rtcp-fb-nack-pli` in the caps, that event
 * becomes an RTCP PLI that reaches the remote encoder. The first frame after dropped ones is
 * flagged DISCONT. A malformed packet is dropped and counted, with at most one warning a second
 * (anyone can send a receiver packets). A unit longer than #rtptiskeldepay:max-unit-size is dropped
 * and its memory freed, so that a unit that never ends costs no more than that. A packet of another
 * SSRC than the last (a sender restarted, behind #rtptiskelguard) starts the stream again: what was
 * partial is dropped and a key frame awaited. The key frame request carries the SSRC and payload
 * type, which #rtpsession needs for its PLI.
 *
 * ## Example launch line
 *
 * The coded performer received on port 5000 (without RTCP), decoded and shown:
 * |[
 * gst-launch-1.0 udpsrc port=5000 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-TI-SKEL, payload=96" ! rtpjitterbuffer ! \
 *     rtptiskeldepay ! tiskeldec ! tirender ! videoconvert ! autovideosink
 * ]|
 *
 * A receiver with RTCP, key frame requests and retransmission is pipelines/site-receiver.sh
 * (docs/rtp-payload.md).
 *
 * See also: #rtptiskelpay, #tiskeldec, #rtpbin
 */
#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>

#include <optional>
#include <string>

#include "core/rate_limit.h"
#include "element_class.h"
#include "elements.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
#include "rtp/skel_rtp.h"

GST_DEBUG_CATEGORY_STATIC(ti_rtp_skel_depay_debug);
#define GST_CAT_DEFAULT ti_rtp_skel_depay_debug

#define TI_TYPE_RTP_SKEL_DEPAY (ti_rtp_skel_depay_get_type())
G_DECLARE_FINAL_TYPE(TiRtpSkelDepay, ti_rtp_skel_depay, TI, RTP_SKEL_DEPAY, GstRTPBaseDepayload)

namespace {

struct Settings {
  guint max_unit_size = guint(ti::rtp::kDefaultMaxUnitBytes);
};

struct Impl {
  Settings settings;  // guarded by the object lock
  // Streaming thread, except that `stats` is copied under the object lock.
  ti::rtp::SkelReassembler reassembler;
  ti::rtp::ReassemblyStats stats;  // guarded by the object lock
  bool have_seq = false;
  guint16 last_seq = 0;
  guint32 ssrc = 0;  // of the packets seen since have_seq
  guint payload_type = 0;
  ti::core::RateLimiter<1> warnings;
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiRtpSkelDepay {
  GstRTPBaseDepayload parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRtpSkelDepay, ti_rtp_skel_depay, GST_TYPE_RTP_BASE_DEPAYLOAD)
GST_ELEMENT_REGISTER_DEFINE(rtptiskeldepay, "rtptiskeldepay", GST_RANK_SECONDARY,
                            TI_TYPE_RTP_SKEL_DEPAY)

static gboolean ti_rtp_skel_depay_set_caps(GstRTPBaseDepayload* depay, GstCaps*) {
  // (The sink template fixes the clock rate.)
  depay->clock_rate = ti::rtp::kSkelClockRate;
  GstCaps* out = gst_caps_new_empty_simple(ti::gst::kSkelMediaType);
  const gboolean ok = gst_pad_set_caps(GST_RTP_BASE_DEPAYLOAD_SRCPAD(depay), out);
  gst_caps_unref(out);
  return ok;
}

// The request names the sender's SSRC and payload type: rtpsession turns it into a PLI only then
// (inside rtpbin, rtpssrcdemux and rtpptdemux add them; a receiver without them does not).
static void ask_for_key_frame(TiRtpSkelDepay* self, const std::string& why) {
  GST_INFO_OBJECT(self, "asking for a key frame: %s", why.c_str());
  GstEvent* event = gst_video_event_new_upstream_force_key_unit(
      GST_CLOCK_TIME_NONE, TRUE, guint(self->impl->reassembler.stats().key_requests));
  gst_structure_set(gst_event_writable_structure(event), "ssrc", G_TYPE_UINT, self->impl->ssrc,
                    "payload", G_TYPE_UINT, self->impl->payload_type, nullptr);
  gst_pad_push_event(GST_RTP_BASE_DEPAYLOAD_SINKPAD(self), event);
}

static void warn_malformed(TiRtpSkelDepay* self, const std::string& problem) {
  std::uint64_t packets = 0;
  if (!self->impl->warnings.event(0, std::uint64_t(g_get_monotonic_time()) * GST_USECOND, packets))
    return;
  GST_ELEMENT_WARNING(self, STREAM, DECODE,
                      ("Dropped %" G_GUINT64_FORMAT " malformed packet(s) since the last warning; "
                       "the last: %s",
                       packets, problem.c_str()),
                      (nullptr));
}

// A new sender (its restart gives it a new SSRC): nothing of the old stream continues into it.
static void follow_ssrc(TiRtpSkelDepay* self, guint32 ssrc) {
  Impl& impl = *self->impl;
  if (impl.have_seq && ssrc != impl.ssrc) {
    GST_INFO_OBJECT(self, "SSRC %u follows %u: waiting for its key frame", ssrc, impl.ssrc);
    impl.reassembler.reset();
    impl.have_seq = false;
  }
  impl.ssrc = ssrc;
}

static guint max_unit_size(TiRtpSkelDepay* self) {
  const ti::gst::ObjectLock lock(self);
  return self->impl->settings.max_unit_size;
}

static GstBuffer* ti_rtp_skel_depay_process(GstRTPBaseDepayload* depay, GstRTPBuffer* rtp) {
  auto* self = TI_RTP_SKEL_DEPAY(depay);
  Impl& impl = *self->impl;
  // Only a gap in the sequence numbers breaks a unit. DISCONT on a packet that follows the last
  // one is no loss: rtpjitterbuffer sets it after a packet it gave up on and then, retransmitted,
  // received after all.
  follow_ssrc(self, gst_rtp_buffer_get_ssrc(rtp));
  impl.payload_type = gst_rtp_buffer_get_payload_type(rtp);
  const guint16 seq = gst_rtp_buffer_get_seq(rtp);
  const bool discont = impl.have_seq && seq != guint16(impl.last_seq + 1);
  impl.have_seq = true;
  impl.last_seq = seq;
  const auto* payload = static_cast<const std::uint8_t*>(gst_rtp_buffer_get_payload(rtp));
  const std::size_t size = gst_rtp_buffer_get_payload_len(rtp);
  ti::rtp::ReassemblyResult result =
      impl.reassembler.push({payload, size}, gst_rtp_buffer_get_timestamp(rtp), discont);
  {
    const ti::gst::ObjectLock lock(self);
    impl.stats = impl.reassembler.stats();
  }
  if (result.malformed)
    warn_malformed(self, result.problem);
  else if (result.dropped)
    GST_DEBUG_OBJECT(self, "dropped %zu: %s", result.dropped, result.problem.c_str());
  if (result.request_key_frame)
    ask_for_key_frame(self, result.problem.empty() ? "no key frame yet" : result.problem);
  for (ti::rtp::SkelUnit& u : result.units) {
    // The unit's bytes become the buffer's memory, without a copy.
    auto* bytes = new std::vector<std::uint8_t>(std::move(u.bytes));
    GstBuffer* out = gst_buffer_new_wrapped_full(
        GstMemoryFlags(0), bytes->data(), bytes->size(), 0, bytes->size(), bytes,
        [](gpointer p) { delete static_cast<std::vector<std::uint8_t>*>(p); });
    if (u.config)
      GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_HEADER);
    else if (!u.key)
      GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_DELTA_UNIT);
    if (u.discont)
      GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_DISCONT);
    gst_rtp_base_depayload_push(depay, out);
  }
  return nullptr;
}

static gboolean ti_rtp_skel_depay_handle_event(GstRTPBaseDepayload* depay, GstEvent* event) {
  if (GST_EVENT_TYPE(event) == GST_EVENT_FLUSH_STOP) {
    auto* self = TI_RTP_SKEL_DEPAY(depay);
    self->impl->reassembler.reset();
    self->impl->have_seq = false;
  }
  return GST_RTP_BASE_DEPAYLOAD_CLASS(ti_rtp_skel_depay_parent_class)->handle_event(depay, event);
}

static GstStateChangeReturn ti_rtp_skel_depay_change_state(GstElement* element,
                                                           GstStateChange transition) {
  auto* self = TI_RTP_SKEL_DEPAY(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    self->impl->reassembler = ti::rtp::SkelReassembler(max_unit_size(self));
    self->impl->have_seq = false;
    self->impl->warnings.reset();
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = {};
  }
  return GST_ELEMENT_CLASS(ti_rtp_skel_depay_parent_class)->change_state(element, transition);
}

static void ti_rtp_skel_depay_class_init(TiRtpSkelDepayClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstRTPBaseDepayloadClass* depay_class = GST_RTP_BASE_DEPAYLOAD_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRtpSkelDepay, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRtpSkelDepay, properties>;
  gobject_class->finalize =
      ti::plugin::finalize_impl<TiRtpSkelDepay, &ti_rtp_skel_depay_parent_class>;
  element_class->change_state = ti_rtp_skel_depay_change_state;
  depay_class->set_caps = ti_rtp_skel_depay_set_caps;
  depay_class->process_rtp_packet = ti_rtp_skel_depay_process;
  depay_class->handle_event = ti_rtp_skel_depay_handle_event;

  properties.add(gobject_class,
                 g_param_spec_uint("max-unit-size", "Maximum unit size",
                                   "Bytes of the largest frame reassembled; a longer one is "
                                   "dropped (a bound on what a unit that never ends costs)",
                                   1, guint(ti::rtp::kMaxUnitBytes),
                                   guint(ti::rtp::kDefaultMaxUnitBytes), ti::plugin::kReadyOnly),
                 &Settings::max_unit_size);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: packets, frames (passed on), key-frames, "
                         "configs, malformed (packets), lost-frames (gaps in the frame numbers), "
                         "dropped (partial units and frames waiting for a key frame), "
                         "key-requests",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const ti::rtp::ReassemblyStats& t = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-rtpskeldepay-stats")
                                      .set("packets", guint64(t.packets))
                                      .set("frames", guint64(t.frames))
                                      .set("key-frames", guint64(t.key_frames))
                                      .set("configs", guint64(t.configs))
                                      .set("malformed", guint64(t.malformed))
                                      .set("lost-frames", guint64(t.lost_frames))
                                      .set("dropped", guint64(t.dropped))
                                      .set("key-requests", guint64(t.key_requests))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class,
                               "application/x-rtp, media=(string)application, "
                               "clock-rate=(int)90000, encoding-name=(string)X-TI-SKEL",
                               ti::gst::kSkelTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "RTP X-TI-SKEL depayloader", "Codec/Depayloader/Network/RTP",
      "Rebuilds skeleton codec frames from RTP packets, asking for a key frame after a loss "
      "(docs/rtp-payload.md)");
  GST_DEBUG_CATEGORY_INIT(ti_rtp_skel_depay_debug, "rtptiskeldepay", 0,
                          "X-TI-SKEL RTP depayloader");
}

static void ti_rtp_skel_depay_init(TiRtpSkelDepay* self) {
  self->impl = new Impl();
}
