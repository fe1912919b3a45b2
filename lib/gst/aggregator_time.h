// What the elements that match their inputs by running time share (ticlustermux, tifuse,
// ticompare: GstAggregator subclasses): reading an input's head frame placed in running time,
// with GAP buffers, frames outside the segment and frames the element calls late dropped on the
// way; moving the output on (its segment's position) when a frame is out, or by one frame period
// when a live deadline passes without one; and the output segment followed from one input's.
// Each element keeps only its selection rule (input_matching.h applies one over a queue and a
// slot).
//
// Two clocks are involved, and the names say which: an input's *running time* (where its frames
// are matched), and the output segment's *position* (the base class's, in the output's stream
// time, which a seek moves). The output functions take the src pad's segment under the element's
// object lock, as GstAggregator does.
// Thread-safety: call from the aggregator's streaming thread.
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <functional>
#include <optional>
#include <string>

#include "gst/timing.h"

namespace ti::gst {

// A frame at the head of an input's queue (left there; this holds one more reference).
struct TimedFrame {
  BufferPtr buffer;
  GstClockTime running_time = 0;
  std::optional<GstClockTime> duration;  // in running time, when known
  GstSegment segment;                    // the input's segment when the frame was read
};

// The pad's segment, copied under its object lock.
GstSegment pad_segment(GstAggregatorPad* pad);

// The pad's name, for messages.
std::string pad_text(GstAggregatorPad* pad);

// The running time of `buffer`'s PTS in `segment`; nullopt without a PTS, in a segment not in
// TIME, or outside the segment.
std::optional<GstClockTime> running_time_of(const GstSegment& segment, GstBuffer* buffer);

// The first frame of `pad`'s queue that `keep` accepts (left at the head), or nullopt when the
// queue is empty. GAP buffers, frames outside the segment and frames `keep` refuses are dropped.
// `keep` may be empty (keep every frame in the segment). `default_duration`
// (GST_CLOCK_TIME_NONE if unknown) stands in for a buffer without one. Throws core::Error naming
// `pad` for a segment not in TIME or a buffer without a PTS: such a frame cannot be matched at
// all ("frames are <verb> by time", e.g. "matched", "fused").
std::optional<TimedFrame> peek_timed(GstAggregatorPad* pad, GstClockTime default_duration,
                                     const char* verb,
                                     const std::function<bool(const TimedFrame&)>& keep = {});

// The output segment's position (its start while there is none).
GstClockTime output_position(GstAggregator* agg);
// The running time of the output position (0 when it has none).
GstClockTime output_running_time(GstAggregator* agg);
// The output segment's position of a running time (GST_CLOCK_TIME_NONE outside the segment).
GstClockTime output_position_of(GstAggregator* agg, GstClockTime running_time);

// Moves the output position on to `position` (never back).
void advance_output_position(GstAggregator* agg, GstClockTime position);
// Moves the output position on to where `running_time` is (never back).
void advance_output_running_time(GstAggregator* agg, GstClockTime running_time);

// The output segment of an element that follows one input's (ticlustermux: the reference
// input's): follow() gives the base class `segment` when it differs from the last one given, with
// the output position kept (brought up to the segment's start); reset() after a flush, so that
// the next segment is given again.
class OutputSegment {
 public:
  void follow(GstAggregator* agg, const GstSegment& segment);
  void reset() { last_.reset(); }

 private:
  std::optional<GstSegment> last_;
};

// The end of an update_src_caps: *ret = `caps` (taken) intersected with `downstream`; when that
// is empty, a NEGOTIATION error "Downstream does not accept <what>" and GST_FLOW_NOT_NEGOTIATED.
GstFlowReturn offer_src_caps(GstAggregator* agg, GstCaps* caps, GstCaps* downstream, GstCaps** ret,
                             const std::string& what);

// One frame period at fps_n / fps_d, or `fallback` while the rate is unknown: how far a live
// timeout without a frame moves the deadline on.
inline GstClockTime period_or(int fps_n, int fps_d, GstClockTime fallback) {
  const GstClockTime period = frame_period(fps_n, fps_d);
  return GST_CLOCK_TIME_IS_VALID(period) ? period : fallback;
}

// A count of an input's missing frames whose first one is reported (a warning on the bus):
// count() counts one and says whether it is the first. The count is read by statistics under
// the element's lock; the caller holds it around count().
struct MissingFrames {
  guint64 frames = 0;
  bool reported = false;
  bool count() {
    ++frames;
    const bool first = !reported;
    reported = true;
    return first;
  }
};

}  // namespace ti::gst
