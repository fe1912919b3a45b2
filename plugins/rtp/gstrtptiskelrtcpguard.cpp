/**
 * SECTION:element-rtptiskelrtcpguard
 * @title: rtptiskelrtcpguard
 *
 * Lets in only the RTCP packets a site receiver should see, before the RTP session keeps any
 * state about them: compound RTCP packets (beginning with a sender or receiver report, their
 * lengths adding up) from at most #rtptiskelrtcpguard:max-sources SSRCs at a time. An SSRC is
 * let in after #rtptiskelrtcpguard:probation reports within 30 s; one silent for 30 s makes room.
 * Every new SSRC of a report otherwise became a source of the session: 35,000 reports with random
 * SSRCs grew a receiver by 23 MB. The receiver decodes without any report from its sender, so a
 * report held back in probation costs nothing but a statistic.
 *
 * Dropped packets are counted in #rtptiskelrtcpguard:stats, with at most one warning a second.
 * The rules are in lib/rtp/rtcp_guard.h.
 *
 * ## Example launch line
 *
 * The RTCP input of a site receiver (pipelines/site-receiver.sh has the whole of it):
 * |[
 * gst-launch-1.0 rtpsession name=s udpsrc port=5001 ! rtptiskelrtcpguard ! s.recv_rtcp_sink \
 *     s.send_rtcp_src ! fakesink async=false
 * ]|
 *
 * See also: #rtptiskelguard, #rtpsession
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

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
#include "rtp/rtcp_guard.h"

GST_DEBUG_CATEGORY_STATIC(ti_rtcp_guard_debug);
#define GST_CAT_DEFAULT ti_rtcp_guard_debug

#define TI_TYPE_RTCP_GUARD (ti_rtcp_guard_get_type())
G_DECLARE_FINAL_TYPE(TiRtcpGuard, ti_rtcp_guard, TI, RTCP_GUARD, GstBaseTransform)

namespace {

struct Settings {
  int probation = 2;
  int max_sources = 4;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  // Streaming thread, except that `stats` is copied under the object lock.
  std::optional<ti::rtp::RtcpGuard> guard;
  ti::core::RateLimiter<1> warnings;
  ti::rtp::RtcpGuardStats stats;  // guarded by the object lock
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiRtcpGuard {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRtcpGuard, ti_rtcp_guard, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(rtptiskelrtcpguard, "rtptiskelrtcpguard", GST_RANK_NONE,
                            TI_TYPE_RTCP_GUARD)

static gboolean ti_rtcp_guard_start(GstBaseTransform* trans) {
  auto* self = TI_RTCP_GUARD(trans);
  ti::rtp::RtcpGuardSettings s;
  {
    const ti::gst::ObjectLock lock(self);
    s.probation = self->impl->settings.probation;
    s.max_sources = std::size_t(self->impl->settings.max_sources);
    self->impl->stats = {};
  }
  self->impl->guard.emplace(s);
  self->impl->warnings.reset();
  return TRUE;
}

static gboolean ti_rtcp_guard_stop(GstBaseTransform* trans) {
  TI_RTCP_GUARD(trans)->impl->guard.reset();
  return TRUE;
}

static GstFlowReturn ti_rtcp_guard_transform_ip(GstBaseTransform* trans, GstBuffer* buffer) {
  auto* self = TI_RTCP_GUARD(trans);
  Impl& impl = *self->impl;
  const std::uint64_t now_ns = std::uint64_t(g_get_monotonic_time()) * GST_USECOND;
  std::string problem;
  bool pass = false;
  {
    const ti::gst::ScopedBufferMap map(buffer);
    if (!map.ok()) {
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot read a packet"), (nullptr));
      return GST_FLOW_ERROR;
    }
    pass = impl.guard->push(map.bytes(), now_ns, problem);
  }
  {
    const ti::gst::ObjectLock lock(self);
    impl.stats = impl.guard->stats();
  }
  if (pass)
    return GST_FLOW_OK;
  GST_LOG_OBJECT(self, "dropped: %s", problem.c_str());
  std::uint64_t packets = 0;
  if (impl.warnings.event(0, now_ns, packets))
    GST_ELEMENT_WARNING(self, STREAM, FAILED,
                        ("Dropped %" G_GUINT64_FORMAT " RTCP packet(s) since the last warning; "
                         "the last: %s",
                         packets, problem.c_str()),
                        (nullptr));
  return GST_BASE_TRANSFORM_FLOW_DROPPED;
}

static void ti_rtcp_guard_class_init(TiRtcpGuardClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRtcpGuard, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRtcpGuard, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRtcpGuard, &ti_rtcp_guard_parent_class>;
  trans_class->start = ti_rtcp_guard_start;
  trans_class->stop = ti_rtcp_guard_stop;
  trans_class->transform_ip = ti_rtcp_guard_transform_ip;

  properties.add(gobject_class,
                 g_param_spec_int("probation", "Probation",
                                  "Reports within 30 s an SSRC must send before it is let in", 1,
                                  100, 2, ti::plugin::kReadyOnly),
                 &Settings::probation);
  properties.add(gobject_class,
                 g_param_spec_int("max-sources", "Maximum sources",
                                  "SSRCs let in at once (one silent for 30 s makes room)", 1, 64, 4,
                                  ti::plugin::kReadyOnly),
                 &Settings::max_sources);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: packets, passed, malformed (not compound "
                         "RTCP), unknown (of an SSRC not let in), sources (SSRCs let in)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const ti::rtp::RtcpGuardStats& t = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-rtcpguard-stats")
                                      .set("packets", guint64(t.packets))
                                      .set("passed", guint64(t.passed))
                                      .set("malformed", guint64(t.malformed))
                                      .set("unknown", guint64(t.unknown))
                                      .set("sources", guint64(t.sources))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, "ANY", "ANY");
  ti::plugin::set_metadata(element_class, "RTCP receiver guard", "Filter/Network/RTP",
                           "Lets in compound RTCP packets of a bounded set of reporting SSRCs, "
                           "dropping and counting the rest (docs/reliability.md)");
  GST_DEBUG_CATEGORY_INIT(ti_rtcp_guard_debug, "rtptiskelrtcpguard", 0, "RTCP receiver guard");
}

static void ti_rtcp_guard_init(TiRtcpGuard* self) {
  self->impl = new Impl();
  gst_base_transform_set_passthrough(GST_BASE_TRANSFORM(self), TRUE);
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
}
