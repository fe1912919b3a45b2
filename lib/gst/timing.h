// Small helpers of the elements that match frames by time (ticlustermux, tifuse, ticompare; see
// also aggregator_time.h): frame periods,
// readable clock times, output frames' times, the GAP buffers GstAggregator makes of GAP events,
// and an owning GstBuffer pointer. Thread-safety: free functions and a value type; no shared state.
#pragma once

#include <gst/gst.h>

#include <memory>
#include <string>

namespace ti::gst {

// One frame at fps_n / fps_d; GST_CLOCK_TIME_NONE when the rate is unknown (0/1) or invalid.
inline GstClockTime frame_period(int fps_n, int fps_d) {
  return fps_n > 0 && fps_d > 0 ? gst_util_uint64_scale(GST_SECOND, fps_d, fps_n)
                                : GST_CLOCK_TIME_NONE;
}

// "0:00:01.066666666", or "none".
inline std::string clock_text(GstClockTime t) {
  if (!GST_CLOCK_TIME_IS_VALID(t))
    return "none";
  g_autofree char* s = g_strdup_printf("%" GST_TIME_FORMAT, GST_TIME_ARGS(t));
  return s;
}

// GstAggregator turns a GAP event on an input into an empty buffer flagged GAP.
inline bool is_gap_buffer(GstBuffer* buffer) {
  return GST_BUFFER_FLAG_IS_SET(buffer, GST_BUFFER_FLAG_GAP) && gst_buffer_get_size(buffer) == 0;
}

// An output frame's times: its PTS and duration, no DTS (raw frames are presented in order), and
// DISCONT when `discont` (the first frame, or one after a gap or a drop).
inline void stamp_frame(GstBuffer* buffer, GstClockTime pts, GstClockTime duration, bool discont) {
  GST_BUFFER_PTS(buffer) = pts;
  GST_BUFFER_DTS(buffer) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION(buffer) = duration;
  if (discont)
    GST_BUFFER_FLAG_SET(buffer, GST_BUFFER_FLAG_DISCONT);
}

struct BufferUnref {
  void operator()(GstBuffer* b) const { gst_buffer_unref(b); }
};
// Owns one reference.
using BufferPtr = std::unique_ptr<GstBuffer, BufferUnref>;

}  // namespace ti::gst
