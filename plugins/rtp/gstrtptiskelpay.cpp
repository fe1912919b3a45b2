/**
 * SECTION:element-rtptiskelpay
 * @title: rtptiskelpay
 *
 * Payloads application/x-ti-skel frames (tiskelenc's output) as RTP packets of the X-TI-SKEL
 * payload format (docs/rtp-payload.md; the code: lib/rtp/skel_rtp.h). Each frame is cut to the
 * MTU, every packet with the frame's timestamp (90 kHz) and the marker bit on its last; one
 * buffer list per frame. The stream's skeleton goes in-band as a config unit (a config frame of
 * the bitstream) before every key frame and again every #rtptiskelpay:config-interval seconds,
 * so that a receiver that joins learns the topology; once known it is also in the source caps as
 * `config` (base64), for SDP.
 *
 * A force-key-unit event from downstream (an RTCP PLI or FIR through rtpbin) goes on upstream to
 * the encoder.
 *
 * ## Example pipeline
 * |[
 * gst-launch-1.0 ... ! tiskelenc ! rtptiskelpay ! udpsink host=127.0.0.1 port=5000
 * ]|
 */
#include <gst/gst.h>
#include <gst/rtp/rtp.h>

#include <algorithm>
#include <exception>
#include <span>
#include <vector>

#include "codec/skel_bitstream.h"
#include "core/error.h"
#include "elements.h"
#include "gst/media_types.h"
#include "gst/pad_template.h"
#include "gst/scoped_map.h"
#include "param_flags.h"
#include "rtp/skel_rtp.h"

GST_DEBUG_CATEGORY_STATIC(ti_rtp_skel_pay_debug);
#define GST_CAT_DEFAULT ti_rtp_skel_pay_debug

#define TI_TYPE_RTP_SKEL_PAY (ti_rtp_skel_pay_get_type())
G_DECLARE_FINAL_TYPE(TiRtpSkelPay, ti_rtp_skel_pay, TI, RTP_SKEL_PAY, GstRTPBasePayload)

namespace {

constexpr guint kDefaultConfigInterval = 1;  // seconds

enum { PROP_0, PROP_CONFIG_INTERVAL, PROP_STATS };

struct Stats {
  guint64 frames = 0, key_frames = 0, configs = 0, packets = 0, bytes = 0;
};

struct Impl {
  guint config_interval = kDefaultConfigInterval;  // guarded by the object lock
  Stats stats;                                     // guarded by the object lock
  // Streaming thread only:
  std::vector<std::uint8_t> config;  // the last key frame's config frame
  GstClockTime config_sent = GST_CLOCK_TIME_NONE;
  std::uint16_t frame_number = 0;
};

}  // namespace

struct _TiRtpSkelPay {
  GstRTPBasePayload parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRtpSkelPay, ti_rtp_skel_pay, GST_TYPE_RTP_BASE_PAYLOAD)
GST_ELEMENT_REGISTER_DEFINE(rtptiskelpay, "rtptiskelpay", GST_RANK_SECONDARY, TI_TYPE_RTP_SKEL_PAY)

static gboolean ti_rtp_skel_pay_set_caps(GstRTPBasePayload* payload, GstCaps*) {
  gst_rtp_base_payload_set_options(payload, "application", TRUE, ti::gst::kSkelRtpEncodingName,
                                   ti::rtp::kSkelClockRate);
  auto* self = TI_RTP_SKEL_PAY(payload);
  if (self->impl->config.empty())
    return gst_rtp_base_payload_set_outcaps(payload, nullptr);
  gchar* b64 = g_base64_encode(self->impl->config.data(), self->impl->config.size());
  const gboolean ok =
      gst_rtp_base_payload_set_outcaps(payload, "config", G_TYPE_STRING, b64, nullptr);
  g_free(b64);
  return ok;
}

// Whether two config frames hold the same skeleton (their numbers may differ).
static bool same_config(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  if (a.empty() || b.empty())
    return a.empty() && b.empty();
  const auto x = ti::codec::frame_body(a), y = ti::codec::frame_body(b);
  return std::equal(x.begin(), x.end(), y.begin(), y.end());
}

// Appends the packets of one unit to `list`; throws core::Error when a packet cannot be made.
static void add_unit(GstRTPBasePayload* payload, std::span<const std::uint8_t> unit, bool key,
                     bool config, std::uint16_t frame_number, GstBuffer* frame, GstBufferList* list,
                     Stats& stats) {
  const std::size_t max_payload = ti::rtp::max_payload_for_mtu(GST_RTP_BASE_PAYLOAD_MTU(payload));
  for (const ti::rtp::Fragment& f :
       ti::rtp::plan_fragments(unit.size(), key, config, frame_number, max_payload)) {
    GstBuffer* out = gst_rtp_base_payload_allocate_output_buffer(
        payload, guint(ti::rtp::kSkelPayloadHeaderBytes + f.size), 0, 0);
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    if (!gst_rtp_buffer_map(out, GST_MAP_WRITE, &rtp)) {
      gst_buffer_unref(out);
      throw ti::core::Error("cannot write an RTP packet");
    }
    auto* p = static_cast<std::uint8_t*>(gst_rtp_buffer_get_payload(&rtp));
    ti::rtp::write_payload_header(f.header, {p, ti::rtp::kSkelPayloadHeaderBytes});
    std::copy_n(unit.data() + f.offset, f.size, p + ti::rtp::kSkelPayloadHeaderBytes);
    gst_rtp_buffer_set_marker(&rtp, !config && f.header.end);
    gst_rtp_buffer_unmap(&rtp);
    GST_BUFFER_PTS(out) = GST_BUFFER_PTS(frame);
    GST_BUFFER_DTS(out) = GST_BUFFER_DTS(frame);
    gst_buffer_list_add(list, out);
    ++stats.packets;
    stats.bytes += f.size;
  }
}

static GstFlowReturn ti_rtp_skel_pay_handle_buffer(GstRTPBasePayload* payload, GstBuffer* buffer) {
  auto* self = TI_RTP_SKEL_PAY(payload);
  Impl& impl = *self->impl;
  GST_OBJECT_LOCK(self);
  const guint interval = impl.config_interval;
  GST_OBJECT_UNLOCK(self);
  GstBufferList* list = gst_buffer_list_new();
  Stats added;
  bool key = false, caps_changed = false;
  {
    const ti::gst::ScopedBufferMap map(buffer);
    if (!map.ok()) {
      gst_buffer_list_unref(list);
      gst_buffer_unref(buffer);
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot read the frame buffer"), (nullptr));
      return GST_FLOW_ERROR;
    }
    try {
      const ti::codec::SkelFrameHeader h = ti::codec::parse_frame_header(map.bytes());
      if (h.type == ti::codec::SkelFrameType::kConfig) {
        // A config frame from upstream: it is the config from now on, sent as such.
        std::vector<std::uint8_t> config(map.bytes().begin(), map.bytes().end());
        caps_changed = !same_config(config, impl.config);
        impl.config = std::move(config);
        impl.config_sent = GST_CLOCK_TIME_NONE;
      } else {
        key = h.type == ti::codec::SkelFrameType::kKey;
        if (key) {
          std::vector<std::uint8_t> config = ti::codec::config_of_key_frame(map.bytes());
          caps_changed = !same_config(config, impl.config);
          impl.config = std::move(config);
        }
        // Without timestamps there is no interval to keep: the config goes with key frames.
        const GstClockTime pts = GST_BUFFER_PTS(buffer);
        const bool due = interval > 0 && !impl.config.empty() && GST_CLOCK_TIME_IS_VALID(pts) &&
                         (!GST_CLOCK_TIME_IS_VALID(impl.config_sent) ||
                          pts >= impl.config_sent + GstClockTime(interval) * GST_SECOND);
        if (key || due) {
          add_unit(payload, impl.config, key, true, impl.frame_number, buffer, list, added);
          impl.config_sent = pts;
          ++added.configs;
        }
        add_unit(payload, map.bytes(), key, false, impl.frame_number, buffer, list, added);
        ++impl.frame_number;
        ++added.frames;
        added.key_frames += key;
      }
    } catch (const std::exception& e) {
      gst_buffer_list_unref(list);
      gst_buffer_unref(buffer);
      GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Cannot payload the frame: %s", e.what()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
  }
  if (caps_changed && !ti_rtp_skel_pay_set_caps(payload, nullptr))
    GST_WARNING_OBJECT(self, "could not put the new config in the caps");
  GST_OBJECT_LOCK(self);
  Stats& t = impl.stats;
  t.frames += added.frames;
  t.key_frames += added.key_frames;
  t.configs += added.configs;
  t.packets += added.packets;
  t.bytes += added.bytes;
  GST_OBJECT_UNLOCK(self);
  gst_buffer_unref(buffer);
  if (gst_buffer_list_length(list) == 0) {
    gst_buffer_list_unref(list);
    return GST_FLOW_OK;
  }
  return gst_rtp_base_payload_push_list(payload, list);
}

static GstStateChangeReturn ti_rtp_skel_pay_change_state(GstElement* element,
                                                         GstStateChange transition) {
  auto* self = TI_RTP_SKEL_PAY(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    self->impl->config.clear();
    self->impl->config_sent = GST_CLOCK_TIME_NONE;
    self->impl->frame_number = 0;
    GST_OBJECT_LOCK(self);
    self->impl->stats = Stats{};
    GST_OBJECT_UNLOCK(self);
  }
  return GST_ELEMENT_CLASS(ti_rtp_skel_pay_parent_class)->change_state(element, transition);
}

static void ti_rtp_skel_pay_set_property(GObject* object, guint id, const GValue* value,
                                         GParamSpec* pspec) {
  auto* self = TI_RTP_SKEL_PAY(object);
  GST_OBJECT_LOCK(self);
  switch (id) {
    case PROP_CONFIG_INTERVAL:
      self->impl->config_interval = g_value_get_uint(value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_rtp_skel_pay_get_property(GObject* object, guint id, GValue* value,
                                         GParamSpec* pspec) {
  auto* self = TI_RTP_SKEL_PAY(object);
  GST_OBJECT_LOCK(self);
  const Stats& t = self->impl->stats;
  switch (id) {
    case PROP_CONFIG_INTERVAL:
      g_value_set_uint(value, self->impl->config_interval);
      break;
    case PROP_STATS:
      g_value_take_boxed(
          value, gst_structure_new("application/x-ti-rtpskelpay-stats", "frames", G_TYPE_UINT64,
                                   t.frames, "key-frames", G_TYPE_UINT64, t.key_frames, "configs",
                                   G_TYPE_UINT64, t.configs, "packets", G_TYPE_UINT64, t.packets,
                                   "bytes", G_TYPE_UINT64, t.bytes, nullptr));
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_rtp_skel_pay_finalize(GObject* object) {
  delete TI_RTP_SKEL_PAY(object)->impl;
  G_OBJECT_CLASS(ti_rtp_skel_pay_parent_class)->finalize(object);
}

static void ti_rtp_skel_pay_class_init(TiRtpSkelPayClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstRTPBasePayloadClass* pay_class = GST_RTP_BASE_PAYLOAD_CLASS(klass);
  gobject_class->set_property = ti_rtp_skel_pay_set_property;
  gobject_class->get_property = ti_rtp_skel_pay_get_property;
  gobject_class->finalize = ti_rtp_skel_pay_finalize;
  element_class->change_state = ti_rtp_skel_pay_change_state;
  pay_class->set_caps = ti_rtp_skel_pay_set_caps;
  pay_class->handle_buffer = ti_rtp_skel_pay_handle_buffer;

  g_object_class_install_property(
      gobject_class, PROP_CONFIG_INTERVAL,
      g_param_spec_uint("config-interval", "Config interval",
                        "Seconds of stream time between config units (the stream's skeleton) "
                        "besides the one before every key frame (0: only before key frames)",
                        0, 3600, kDefaultConfigInterval, ti::plugin::kPlaying));
  g_object_class_install_property(
      gobject_class, PROP_STATS,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames, key-frames, configs (config units "
                         "sent), packets, bytes (of units, without headers)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly));

  ti::gst::add_pad_template(element_class, "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
                            ti::gst::kSkelTemplateCaps);
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            "application/x-rtp, media=(string)application, "
                            "clock-rate=(int)90000, encoding-name=(string)X-TI-SKEL");
  gst_element_class_set_static_metadata(
      element_class, "RTP X-TI-SKEL payloader", "Codec/Payloader/Network/RTP",
      "Payloads skeleton codec frames as RTP packets (docs/rtp-payload.md)",
      "The teleimmersion developers");
  GST_DEBUG_CATEGORY_INIT(ti_rtp_skel_pay_debug, "rtptiskelpay", 0, "X-TI-SKEL RTP payloader");
}

static void ti_rtp_skel_pay_init(TiRtpSkelPay* self) {
  self->impl = new Impl();
}
