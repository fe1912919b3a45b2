/**
 * SECTION:element-rtptiskelpay
 * @title: rtptiskelpay
 *
 * Payloads application/x-ti-skel frames (tiskelenc's output) as RTP packets of the X-TI-SKEL
 * payload format.
 *
 * The format is in docs/rtp-payload.md, the code in lib/rtp/skel_rtp.h. Each frame is cut to the
 * MTU, every packet with the frame's timestamp (90 kHz) and the marker bit on its last; one
 * buffer list per frame, or per group of packets when paced. The stream's skeleton goes in-band as
 * a config unit (a config frame of the bitstream) before every key frame and again every
 * #rtptiskelpay:config-interval seconds, so that a receiver that joins learns the topology; once
 * known it is also in the source caps as `config` (base64), for SDP, with `rtcp-fb-nack-pli`
 * (a picture loss indication brings a key frame).
 *
 * A force-key-unit event from downstream (an RTCP PLI or FIR through rtpbin) goes on upstream to
 * the encoder.
 *
 * The packets of a frame are paced (#rtptiskelpay:pacing): spread over that share of the frame
 * interval (the buffer's duration, else the caps' framerate, else the time since the previous
 * frame), from when the frame is due on the clock (base time + running time + the pipeline's
 * latency, when a sink that syncs plays it), in groups of at least 16 kB at least 1 ms apart, so
 * that a key frame of hundreds of kilobytes does not overflow a receiver's socket buffer as one
 * burst. Frames under 32 kB go at once. A frame that comes late is compressed into what is left
 * of its window, or sent at once, and so is the rest of a frame after a wait that ended late: the
 * delay does not add up. When every frame comes late (sinks that do not sync, after the
 * pipeline's processing time), the windows begin when frames usually come. Like a sink with
 * sync=true, the payloader sends in real time: frames due later than they come wait for their
 * time. Without a clock, outside PLAYING, or without a frame interval, frames go at once; a flush
 * or a state change down from PLAYING interrupts the wait. The RTP timestamp of every packet
 * stays its frame's.
 *
 * ## Example launch lines
 *
 * The studio's coded performer (one cluster) to this machine, paced over half a frame interval:
 * |[
 * gst-launch-1.0 tistudiosrc output=rgbd is-live=true ! tifuse ! tiskelenc ! rtptiskelpay ! \
 *     udpsink host=127.0.0.1 port=5000
 * ]|
 *
 * Every frame as one burst, for the least latency to a receiver with a large socket buffer:
 * |[
 * gst-launch-1.0 tistudiosrc output=rgbd is-live=true ! tifuse ! tiskelenc ! \
 *     rtptiskelpay pacing=0 ! udpsink host=127.0.0.1 port=5000
 * ]|
 *
 * A sender with RTCP and retransmission is pipelines/site-sender.sh (docs/rtp-payload.md).
 *
 * See also: #rtptiskeldepay, #tiskelenc, #rtpbin
 */
#include <gst/gst.h>
#include <gst/rtp/rtp.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <span>
#include <vector>

#include "codec/skel_bitstream.h"
#include "core/error.h"
#include "element_class.h"
#include "elements.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "gst/timing.h"
#include "param_flags.h"
#include "property_table.h"
#include "rtp/pacing.h"
#include "rtp/skel_rtp.h"

GST_DEBUG_CATEGORY_STATIC(ti_rtp_skel_pay_debug);
#define GST_CAT_DEFAULT ti_rtp_skel_pay_debug

#define TI_TYPE_RTP_SKEL_PAY (ti_rtp_skel_pay_get_type())
G_DECLARE_FINAL_TYPE(TiRtpSkelPay, ti_rtp_skel_pay, TI, RTP_SKEL_PAY, GstRTPBasePayload)

namespace {

constexpr guint kDefaultConfigInterval = 1;  // seconds
constexpr double kDefaultPacing = 0.5;       // of the frame interval

struct Stats {
  guint64 frames = 0, key_frames = 0, configs = 0, packets = 0, bytes = 0;
  guint64 paced_frames = 0;  // sent in more than one group
  guint64 late_frames = 0;   // came after the end of their pacing window: sent at once
  GstClockTime waited = 0;   // in the pacing waits
};

struct Settings {
  guint config_interval = kDefaultConfigInterval;
  double pacing = kDefaultPacing;
};

struct Impl {
  // Guarded by the object lock:
  Settings settings;
  Stats stats;
  GstClockTime latency = 0;       // the pipeline's, from the LATENCY event
  bool playing = false;           // PLAYING: waits are allowed
  bool flushing = false;          // a flush or a stop: no waits, the frame's rest is dropped
  GstClockID clock_id = nullptr;  // the pacing wait in progress
  bool reset_pacer = false;       // the lateness of past frames no longer holds
  // Streaming thread only:
  std::vector<std::uint8_t> config;  // the last key frame's config frame
  GstClockTime config_sent = GST_CLOCK_TIME_NONE;
  std::uint16_t frame_number = 0;
  GstClockTime caps_interval = GST_CLOCK_TIME_NONE;  // from the caps' framerate
  GstClockTime last_pts = GST_CLOCK_TIME_NONE;       // of the previous frame
  bool said_unpaced = false;                         // the debug log said why frames are not paced
  ti::rtp::FramePacer pacer;
};

ti::plugin::PropertyTable<Impl> properties;

using Packets = std::vector<ti::gst::BufferPtr>;

}  // namespace

struct _TiRtpSkelPay {
  GstRTPBasePayload parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRtpSkelPay, ti_rtp_skel_pay, GST_TYPE_RTP_BASE_PAYLOAD)
GST_ELEMENT_REGISTER_DEFINE(rtptiskelpay, "rtptiskelpay", GST_RANK_SECONDARY, TI_TYPE_RTP_SKEL_PAY)

static gboolean ti_rtp_skel_pay_set_caps(GstRTPBasePayload* payload, GstCaps* caps) {
  gst_rtp_base_payload_set_options(payload, "application", TRUE, ti::gst::kSkelRtpEncodingName,
                                   ti::rtp::kSkelClockRate);
  auto* self = TI_RTP_SKEL_PAY(payload);
  if (caps) {  // new sink caps (not only a new config)
    int fps_n = 0, fps_d = 1;
    const GstStructure* s = gst_caps_get_structure(caps, 0);
    self->impl->caps_interval = gst_structure_get_fraction(s, "framerate", &fps_n, &fps_d)
                                    ? ti::gst::frame_period(fps_n, fps_d)
                                    : GST_CLOCK_TIME_NONE;
  }
  // rtcp-fb-nack-pli: the encoder answers a picture loss indication (which rtpsession turns
  // into an upstream force-key-unit event) with a key frame; an SDP made from these caps (as
  // gst-rtsp-server makes one) says so with a=rtcp-fb:PT nack pli.
  if (self->impl->config.empty())
    return gst_rtp_base_payload_set_outcaps(payload, "rtcp-fb-nack-pli", G_TYPE_BOOLEAN, TRUE,
                                            nullptr);
  gchar* b64 = g_base64_encode(self->impl->config.data(), self->impl->config.size());
  const gboolean ok = gst_rtp_base_payload_set_outcaps(
      payload, "config", G_TYPE_STRING, b64, "rtcp-fb-nack-pli", G_TYPE_BOOLEAN, TRUE, nullptr);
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

// Appends the packets of one unit to `packets`; throws core::Error when a packet cannot be made.
static void add_unit(GstRTPBasePayload* payload, std::span<const std::uint8_t> unit, bool key,
                     bool config, std::uint16_t frame_number, GstBuffer* frame, Packets& packets,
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
    // Every packet keeps the frame's PTS, from which the base class makes the RTP timestamp.
    GST_BUFFER_PTS(out) = GST_BUFFER_PTS(frame);
    GST_BUFFER_DTS(out) = GST_BUFFER_DTS(frame);
    packets.emplace_back(out);
    ++stats.packets;
    stats.bytes += f.size;
  }
}

// Pushes packets [first, first + count) as one buffer list.
static GstFlowReturn push_packets(GstRTPBasePayload* payload, Packets& packets, std::size_t first,
                                  std::size_t count) {
  GstBufferList* list = gst_buffer_list_new_sized(guint(count));
  for (std::size_t i = first; i < first + count; ++i)
    gst_buffer_list_add(list, packets[i].release());
  return gst_rtp_base_payload_push_list(payload, list);
}

// The time between frames: the buffer's duration, else the caps' framerate, else the time since
// the previous frame; GST_CLOCK_TIME_NONE without any.
static GstClockTime frame_interval(const Impl& impl, GstBuffer* frame) {
  if (GST_BUFFER_DURATION_IS_VALID(frame) && GST_BUFFER_DURATION(frame) > 0)
    return GST_BUFFER_DURATION(frame);
  if (GST_CLOCK_TIME_IS_VALID(impl.caps_interval))
    return impl.caps_interval;
  const GstClockTime pts = GST_BUFFER_PTS(frame);
  if (GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(impl.last_pts) && pts > impl.last_pts)
    return pts - impl.last_pts;
  return GST_CLOCK_TIME_NONE;
}

// Waits on `clock` until `time`. False when there is no waiting (not PLAYING) or the wait was
// unscheduled; `ret` is then GST_FLOW_FLUSHING for a flush or a stop, and stays as it is for a
// pause (the rest of the frame goes at once).
static bool wait_until(TiRtpSkelPay* self, GstClock* clock, GstClockTime time, GstFlowReturn& ret) {
  Impl& impl = *self->impl;
  GstClockID id = nullptr;
  {
    const ti::gst::ObjectLock lock(self);
    if (impl.flushing)
      ret = GST_FLOW_FLUSHING;
    else if (impl.playing)
      id = impl.clock_id = gst_clock_new_single_shot_id(clock, time);
  }
  if (!id)
    return false;
  const GstClockReturn r = gst_clock_id_wait(id, nullptr);
  GST_OBJECT_LOCK(self);
  impl.clock_id = nullptr;
  const bool flushing = impl.flushing;
  GST_OBJECT_UNLOCK(self);
  gst_clock_id_unref(id);
  if (r != GST_CLOCK_UNSCHEDULED)
    return true;
  GST_DEBUG_OBJECT(self, "pacing wait interrupted (%s)", flushing ? "flush or stop" : "pause");
  if (flushing)
    ret = GST_FLOW_FLUSHING;
  return false;
}

// Says once, in the debug log, why frames go unpaced, and pushes them at once.
static GstFlowReturn push_unpaced(TiRtpSkelPay* self, Packets& packets, const char* why) {
  if (!self->impl->said_unpaced) {
    GST_DEBUG_OBJECT(self, "frames sent without pacing: %s", why);
    self->impl->said_unpaced = true;
  }
  return push_packets(GST_RTP_BASE_PAYLOAD(self), packets, 0, packets.size());
}

// The element's clock (a reference) when PLAYING, nullptr otherwise; and when a frame of that
// running time is due on it.
static GstClock* playing_clock(TiRtpSkelPay* self, GstClockTime running, GstClockTime& due) {
  Impl& impl = *self->impl;
  GstClock* clock = nullptr;
  {
    const ti::gst::ObjectLock lock(self);
    if (impl.playing && GST_ELEMENT_CLOCK(self)) {
      clock = GST_CLOCK(gst_object_ref(GST_ELEMENT_CLOCK(self)));
      due = GST_ELEMENT_CAST(self)->base_time + running + impl.latency;
    }
    if (impl.reset_pacer)
      impl.pacer.reset();
    impl.reset_pacer = false;
  }
  return clock;
}

// Where the groups of a frame's packets go on the clock: at `start` + their offsets, within a
// window that ends at `end`.
struct Schedule {
  std::vector<ti::rtp::PacketGroup> groups;
  GstClock* clock = nullptr;  // a reference; none while not PLAYING
  GstClockTime start = 0, end = 0;
};

// Pushes the groups of `s` at their times; adds to the pacing figures of `added`.
static GstFlowReturn send_groups(TiRtpSkelPay* self, Packets& packets,
                                 std::span<const std::size_t> sizes, Schedule& s,
                                 GstClockTime running, GstClockTime window, Stats& added) {
  GstFlowReturn ret = GST_FLOW_OK;
  bool wait = true;  // until a pause interrupts the waits
  std::size_t pushes = 0;
  for (std::size_t g = 0; g < s.groups.size() && ret == GST_FLOW_OK; ++g) {
    if (g > 0 && !s.clock) {
      GstClockTime due = 0;
      s.clock = playing_clock(self, running, due);
      s.start = due;
      s.end = due + window;
      wait = s.clock != nullptr;
    }
    if (s.clock && wait) {
      const GstClockTime at = s.start + s.groups[g].offset_ns;
      GstClockTime now = gst_clock_get_time(s.clock);
      if (at > now) {
        wait = wait_until(self, s.clock, at, ret);
        if (ret != GST_FLOW_OK)
          break;
        if (wait)
          added.waited += at - now;
        now = gst_clock_get_time(s.clock);
      }
      if (wait && g > 0 && now > at + ti::rtp::kMinPacingGapNs) {
        // Behind (a wait ended late, a sink held the first group): this group now, the rest
        // spread over what is left of the window.
        GST_LOG_OBJECT(self, "%" GST_TIME_FORMAT " behind at group %zu", GST_TIME_ARGS(now - at),
                       g);
        s.groups = ti::rtp::plan_rest(sizes, s.groups[g].first, now, s.end);
        s.start = now;
        g = 0;
      }
    }
    const ti::rtp::PacketGroup& group = s.groups[g];
    const std::size_t count = wait ? group.count : packets.size() - group.first;
    GST_TRACE_OBJECT(self, "group %zu: packets %zu-%zu", g, group.first, group.first + count - 1);
    ret = push_packets(GST_RTP_BASE_PAYLOAD(self), packets, group.first, count);
    ++pushes;
    if (!wait)
      break;
  }
  added.paced_frames += pushes > 1;
  return ret;
}

// Sends a frame's packets, spread over `fraction` of the frame interval on the element's clock
// (docs/rtp-payload.md, "Pacing"); adds to the pacing figures of `added`.
static GstFlowReturn send_frame(TiRtpSkelPay* self, Packets& packets, GstBuffer* frame,
                                double fraction, Stats& added) {
  auto* payload = GST_RTP_BASE_PAYLOAD(self);
  Impl& impl = *self->impl;
  if (fraction <= 0 || packets.size() < 2)
    return push_packets(payload, packets, 0, packets.size());
  const GstClockTime interval = frame_interval(impl, frame);
  if (!GST_CLOCK_TIME_IS_VALID(interval))
    return push_unpaced(self, packets,
                        "no frame interval (no duration, caps framerate or previous timestamp)");
  const GstClockTime running =
      gst_segment_to_running_time(&payload->segment, GST_FORMAT_TIME, GST_BUFFER_PTS(frame));
  if (!GST_CLOCK_TIME_IS_VALID(running))
    return push_unpaced(self, packets, "no running time (no timestamp, or outside the segment)");
  impl.said_unpaced = false;

  std::vector<std::size_t> sizes;
  sizes.reserve(packets.size());
  for (const ti::gst::BufferPtr& p : packets)
    sizes.push_back(gst_buffer_get_size(p.get()));
  const double rate = std::abs(payload->segment.rate);
  const auto window = GstClockTime(fraction * double(interval) / (rate > 0 ? rate : 1.0));
  Schedule s;
  GstClockTime due = 0;
  s.clock = playing_clock(self, running, due);
  if (s.clock) {
    ti::rtp::FramePacer::Plan plan =
        impl.pacer.plan(sizes, due, gst_clock_get_time(s.clock), window);
    GST_LOG_OBJECT(self, "%zu packets in %zu groups over %" GST_TIME_FORMAT " from %s%s",
                   packets.size(), plan.groups.size(), GST_TIME_ARGS(plan.end_ns - plan.start_ns),
                   ti::gst::clock_text(plan.start_ns).c_str(),
                   plan.late         ? " (late: at once)"
                   : plan.compressed ? " (late: compressed)"
                                     : "");
    added.late_frames += plan.late;
    s.groups = std::move(plan.groups);
    s.start = plan.start_ns;
    s.end = plan.end_ns;
  } else {
    // Not PLAYING, or no clock: the first group, which a sink prerolls (and holds until
    // PLAYING); the rest from when the frame is due once PLAYING, at once otherwise.
    s.groups = ti::rtp::plan_pacing(sizes, window);
  }
  const GstFlowReturn ret = send_groups(self, packets, sizes, s, running, window, added);
  if (s.clock)
    gst_object_unref(s.clock);
  return ret;
}

static GstFlowReturn ti_rtp_skel_pay_handle_buffer(GstRTPBasePayload* payload, GstBuffer* buffer) {
  auto* self = TI_RTP_SKEL_PAY(payload);
  Impl& impl = *self->impl;
  const Settings settings = ti::gst::locked_copy(self, impl.settings);
  const guint interval = settings.config_interval;
  const double pacing = settings.pacing;
  const ti::gst::BufferPtr frame(buffer);
  Packets packets;
  Stats added;
  bool key = false, caps_changed = false;
  {
    const ti::gst::ScopedBufferMap map(buffer);
    if (!map.ok()) {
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
          add_unit(payload, impl.config, key, true, impl.frame_number, buffer, packets, added);
          impl.config_sent = pts;
          ++added.configs;
        }
        add_unit(payload, map.bytes(), key, false, impl.frame_number, buffer, packets, added);
        ++impl.frame_number;
        ++added.frames;
        added.key_frames += key;
      }
    } catch (const std::exception& e) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Cannot payload the frame: %s", e.what()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
  }
  if (caps_changed && !ti_rtp_skel_pay_set_caps(payload, nullptr))
    GST_WARNING_OBJECT(self, "could not put the new config in the caps");
  GstFlowReturn ret = GST_FLOW_OK;
  if (added.frames > 0) {
    ret = send_frame(self, packets, buffer, pacing, added);
    impl.last_pts = GST_BUFFER_PTS(buffer);
  }
  GST_OBJECT_LOCK(self);
  Stats& t = impl.stats;
  t.frames += added.frames;
  t.key_frames += added.key_frames;
  t.configs += added.configs;
  t.packets += added.packets;
  t.bytes += added.bytes;
  t.paced_frames += added.paced_frames;
  t.late_frames += added.late_frames;
  t.waited += added.waited;
  GST_OBJECT_UNLOCK(self);
  return ret;
}

// Interrupts the pacing wait in progress, if any; with the object lock held.
static void unschedule_locked(Impl& impl) {
  if (impl.clock_id)
    gst_clock_id_unschedule(impl.clock_id);
}

static GstStateChangeReturn ti_rtp_skel_pay_change_state(GstElement* element,
                                                         GstStateChange transition) {
  auto* self = TI_RTP_SKEL_PAY(element);
  Impl& impl = *self->impl;
  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      impl.config.clear();
      impl.config_sent = GST_CLOCK_TIME_NONE;
      impl.frame_number = 0;
      impl.caps_interval = GST_CLOCK_TIME_NONE;
      impl.last_pts = GST_CLOCK_TIME_NONE;
      impl.said_unpaced = false;
      impl.pacer.reset();
      {
        const ti::gst::ObjectLock lock(self);
        impl.stats = Stats{};
        impl.flushing = false;
      }
      break;
    case GST_STATE_CHANGE_PAUSED_TO_PLAYING: {
      const ti::gst::ObjectLock lock(self);
      impl.playing = true;
      impl.reset_pacer = true;  // a new base time
    } break;
    case GST_STATE_CHANGE_PLAYING_TO_PAUSED: {
      const ti::gst::ObjectLock lock(self);
      impl.playing = false;
      unschedule_locked(impl);
    } break;
    case GST_STATE_CHANGE_PAUSED_TO_READY: {
      // Before the base class deactivates the pads, which waits for the streaming thread.
      GST_OBJECT_LOCK(self);
      impl.playing = false;
      impl.flushing = true;
      unschedule_locked(impl);
      const Stats t = impl.stats;
      GST_OBJECT_UNLOCK(self);
      GST_INFO_OBJECT(self,
                      "%" G_GUINT64_FORMAT " frames (%" G_GUINT64_FORMAT " key), %" G_GUINT64_FORMAT
                      " packets, %" G_GUINT64_FORMAT " frames paced, %" G_GUINT64_FORMAT
                      " late, %.1f ms waited",
                      t.frames, t.key_frames, t.packets, t.paced_frames, t.late_frames,
                      double(t.waited) / double(GST_MSECOND));
      break;
    }
    default:
      break;
  }
  return GST_ELEMENT_CLASS(ti_rtp_skel_pay_parent_class)->change_state(element, transition);
}

static gboolean ti_rtp_skel_pay_sink_event(GstRTPBasePayload* payload, GstEvent* event) {
  auto* self = TI_RTP_SKEL_PAY(payload);
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_FLUSH_START: {
      const ti::gst::ObjectLock lock(self);
      self->impl->flushing = true;
      unschedule_locked(*self->impl);
    } break;
    case GST_EVENT_FLUSH_STOP: {
      const ti::gst::ObjectLock lock(self);
      self->impl->flushing = false;
      self->impl->reset_pacer = true;
    } break;
    default:
      break;
  }
  return GST_RTP_BASE_PAYLOAD_CLASS(ti_rtp_skel_pay_parent_class)->sink_event(payload, event);
}

static gboolean ti_rtp_skel_pay_src_event(GstRTPBasePayload* payload, GstEvent* event) {
  auto* self = TI_RTP_SKEL_PAY(payload);
  if (GST_EVENT_TYPE(event) == GST_EVENT_LATENCY) {
    GstClockTime latency = 0;
    gst_event_parse_latency(event, &latency);
    GST_DEBUG_OBJECT(self, "latency %" GST_TIME_FORMAT ": frames are due that much later",
                     GST_TIME_ARGS(latency));
    const ti::gst::ObjectLock lock(self);
    self->impl->latency = latency;
    self->impl->reset_pacer = true;
  }
  return GST_RTP_BASE_PAYLOAD_CLASS(ti_rtp_skel_pay_parent_class)->src_event(payload, event);
}

static void ti_rtp_skel_pay_class_init(TiRtpSkelPayClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstRTPBasePayloadClass* pay_class = GST_RTP_BASE_PAYLOAD_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRtpSkelPay, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRtpSkelPay, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRtpSkelPay, &ti_rtp_skel_pay_parent_class>;
  element_class->change_state = ti_rtp_skel_pay_change_state;
  pay_class->set_caps = ti_rtp_skel_pay_set_caps;
  pay_class->handle_buffer = ti_rtp_skel_pay_handle_buffer;
  pay_class->sink_event = ti_rtp_skel_pay_sink_event;
  pay_class->src_event = ti_rtp_skel_pay_src_event;

  properties.add(
      gobject_class,
      g_param_spec_uint("config-interval", "Config interval",
                        "Seconds of stream time between config units (the stream's skeleton) "
                        "besides the one before every key frame (0: only before key frames)",
                        0, 3600, kDefaultConfigInterval, ti::plugin::kPlaying),
      &Settings::config_interval);
  properties.add(
      gobject_class,
      g_param_spec_double("pacing", "Pacing",
                          "Share of the frame interval over which a frame's packets are spread, "
                          "from when the frame is due (0: each frame as one burst)",
                          0, 1, kDefaultPacing, ti::plugin::kPlaying),
      &Settings::pacing);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames, key-frames, configs (config units "
                         "sent), packets, bytes (of units, without headers), paced-frames (sent "
                         "in more than one group), late-frames (after their pacing window: at "
                         "once), wait-ms (the time the pacing waited)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& t = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-rtpskelpay-stats")
                                      .set("frames", guint64(t.frames))
                                      .set("key-frames", guint64(t.key_frames))
                                      .set("configs", guint64(t.configs))
                                      .set("packets", guint64(t.packets))
                                      .set("bytes", guint64(t.bytes))
                                      .set("paced-frames", guint64(t.paced_frames))
                                      .set("late-frames", guint64(t.late_frames))
                                      .set("wait-ms", double(t.waited) / double(GST_MSECOND))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kSkelTemplateCaps,
                               "application/x-rtp, media=(string)application, "
                               "clock-rate=(int)90000, encoding-name=(string)X-TI-SKEL");
  ti::plugin::set_metadata(element_class, "RTP X-TI-SKEL payloader", "Codec/Payloader/Network/RTP",
                           "Payloads skeleton codec frames as RTP packets (docs/rtp-payload.md)");
  GST_DEBUG_CATEGORY_INIT(ti_rtp_skel_pay_debug, "rtptiskelpay", 0, "X-TI-SKEL RTP payloader");
}

static void ti_rtp_skel_pay_init(TiRtpSkelPay* self) {
  self->impl = new Impl();
}
