#include "gst/aggregator_time.h"

#include "core/error.h"
#include "gst/object_lock.h"

namespace ti::gst {

GstSegment pad_segment(GstAggregatorPad* pad) {
  const ObjectLock lock(pad);
  return pad->segment;
}

std::string pad_text(GstAggregatorPad* pad) {
  g_autofree char* name = gst_pad_get_name(GST_PAD(pad));
  return name ? name : "(unnamed pad)";
}

std::optional<GstClockTime> running_time_of(const GstSegment& segment, GstBuffer* buffer) {
  if (!GST_BUFFER_PTS_IS_VALID(buffer) || segment.format != GST_FORMAT_TIME)
    return std::nullopt;
  const GstClockTime rt =
      gst_segment_to_running_time(&segment, GST_FORMAT_TIME, GST_BUFFER_PTS(buffer));
  if (!GST_CLOCK_TIME_IS_VALID(rt))
    return std::nullopt;
  return rt;
}

namespace {

// Places `buffer` in `segment`'s running time (see peek_timed); nullopt outside the segment.
std::optional<TimedFrame> place_in_time(GstAggregatorPad* pad, const GstSegment& segment,
                                        GstBuffer* buffer, GstClockTime default_duration,
                                        const char* verb) {
  if (segment.format != GST_FORMAT_TIME)
    throw core::Error(pad_text(pad) + ": needs a TIME segment (frames are " + verb + " by time)");
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  if (!GST_CLOCK_TIME_IS_VALID(pts))
    throw core::Error(pad_text(pad) + ": a buffer without a timestamp (frames are " + verb +
                      " by time)");
  const std::optional<GstClockTime> start = running_time_of(segment, buffer);
  if (!start)
    return std::nullopt;
  const GstClockTime rt = *start;
  GstClockTime duration = GST_BUFFER_DURATION(buffer);
  if (!GST_CLOCK_TIME_IS_VALID(duration))
    duration = default_duration;
  TimedFrame f{BufferPtr(gst_buffer_ref(buffer)), rt, std::nullopt, segment};
  if (GST_CLOCK_TIME_IS_VALID(duration)) {
    const GstClockTime end = gst_segment_to_running_time(&segment, GST_FORMAT_TIME, pts + duration);
    f.duration = GST_CLOCK_TIME_IS_VALID(end) && end >= rt ? end - rt : duration;
  }
  return f;
}

}  // namespace

std::optional<TimedFrame> peek_timed(GstAggregatorPad* pad, GstClockTime default_duration,
                                     const char* verb,
                                     const std::function<bool(const TimedFrame&)>& keep) {
  for (;;) {
    BufferPtr buffer(gst_aggregator_pad_peek_buffer(pad));
    if (!buffer)
      return std::nullopt;
    if (!is_gap_buffer(buffer.get())) {  // a GAP event: this input has no frame for that time
      std::optional<TimedFrame> f =
          place_in_time(pad, pad_segment(pad), buffer.get(), default_duration, verb);
      if (!f)
        GST_DEBUG_OBJECT(pad, "dropping a frame outside the segment");
      else if (!keep || keep(*f))
        return f;
    }
    gst_aggregator_pad_drop_buffer(pad);
  }
}

GstFlowReturn offer_src_caps(GstAggregator* agg, GstCaps* caps, GstCaps* downstream, GstCaps** ret,
                             const std::string& what) {
  GstCaps* result = gst_caps_intersect_full(caps, downstream, GST_CAPS_INTERSECT_FIRST);
  gst_caps_unref(caps);
  if (gst_caps_is_empty(result)) {
    gst_caps_unref(result);
    GST_ELEMENT_ERROR(agg, CORE, NEGOTIATION, ("Downstream does not accept %s", what.c_str()),
                      ("downstream accepts %" GST_PTR_FORMAT, downstream));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  *ret = result;
  return GST_FLOW_OK;
}

namespace {

GstSegment& output_segment(GstAggregator* agg) {
  return GST_AGGREGATOR_PAD(GST_AGGREGATOR_SRC_PAD(agg))->segment;
}

void advance_locked(GstSegment& seg, GstClockTime position) {
  if (GST_CLOCK_TIME_IS_VALID(position) &&
      (!GST_CLOCK_TIME_IS_VALID(seg.position) || position > seg.position))
    seg.position = position;
}

bool same_segment(const GstSegment& a, const GstSegment& b) {
  return a.format == b.format && a.flags == b.flags && a.rate == b.rate &&
         a.applied_rate == b.applied_rate && a.base == b.base && a.offset == b.offset &&
         a.start == b.start && a.stop == b.stop && a.time == b.time;
}

}  // namespace

void OutputSegment::follow(GstAggregator* agg, const GstSegment& segment) {
  if (last_ && same_segment(*last_, segment))
    return;
  GstSegment s = segment;
  s.position = with_lock(agg, [&] { return output_segment(agg).position; });
  if (GST_CLOCK_TIME_IS_VALID(s.position) && s.position < s.start)
    s.position = s.start;
  gst_aggregator_update_segment(agg, &s);
  last_ = segment;
}

GstClockTime output_position(GstAggregator* agg) {
  const ObjectLock lock(agg);
  const GstSegment& seg = output_segment(agg);
  return GST_CLOCK_TIME_IS_VALID(seg.position) ? seg.position : seg.start;
}

GstClockTime output_running_time(GstAggregator* agg) {
  const ObjectLock lock(agg);
  const GstSegment& seg = output_segment(agg);
  const GstClockTime p = GST_CLOCK_TIME_IS_VALID(seg.position) ? seg.position : seg.start;
  const GstClockTime rt = gst_segment_to_running_time(&seg, GST_FORMAT_TIME, p);
  return GST_CLOCK_TIME_IS_VALID(rt) ? rt : 0;
}

GstClockTime output_position_of(GstAggregator* agg, GstClockTime running_time) {
  const ObjectLock lock(agg);
  return gst_segment_position_from_running_time(&output_segment(agg), GST_FORMAT_TIME,
                                                running_time);
}

void advance_output_position(GstAggregator* agg, GstClockTime position) {
  const ObjectLock lock(agg);
  advance_locked(output_segment(agg), position);
}

void advance_output_running_time(GstAggregator* agg, GstClockTime running_time) {
  const ObjectLock lock(agg);
  GstSegment& seg = output_segment(agg);
  advance_locked(seg, gst_segment_position_from_running_time(&seg, GST_FORMAT_TIME, running_time));
}

}  // namespace ti::gst
