// SlottedInput (lib/gst/input_matching.h) on the input of a real GstAggregator (test_aggregator.h)
// whose aggregate() runs the test's step, fed and read through GstHarness.
#include <gst/base/gstaggregator.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "gst/input_matching.h"
#include "test_aggregator.h"

using ti::gst::Chosen;
using ti::gst::InputChoice;
using ti::gst::SlottedInput;

namespace {

constexpr GstClockTime kMs = GST_MSECOND;
constexpr GstClockTime kTolerance = 10 * kMs;

struct Matcher;
// One aggregate(): what the test does with its input.
using Step = std::function<GstFlowReturn(Matcher&, bool more_may_come)>;

struct Matcher {
  GstAggregator* agg = nullptr;
  SlottedInput input;
  Step step;

  // Outputs a buffer telling what was chosen: the frame's PTS (none for kNone), where in OFFSET.
  GstFlowReturn report(const InputChoice& c) {
    GstBuffer* out = gst_buffer_new();
    GST_BUFFER_PTS(out) = c.where == Chosen::kNone ? GST_CLOCK_TIME_NONE
                                                   : GST_BUFFER_PTS(input.frame(c).buffer.get());
    GST_BUFFER_OFFSET(out) = guint64(c.where);
    return gst_aggregator_finish_buffer(agg, out);
  }
};

// A test aggregator whose input is a SlottedInput, in a harness; `step` runs on the aggregator's
// thread.
class MatcherHarness {
 public:
  explicit MatcherHarness(Step step, GstClockTime frame_period = GST_CLOCK_TIME_NONE) {
    GstElement* element = ti::test::make_test_aggregator([this](GstAggregator*, bool timeout) {
      const bool more = !timeout && !gst_aggregator_pad_is_eos(m_.input.pad());
      return m_.step(m_, more);
    });
    m_.agg = GST_AGGREGATOR(element);
    m_.input = SlottedInput(ti::test::test_aggregator_input(element), "matched");
    m_.input.set_frame_period(frame_period);
    m_.step = std::move(step);
    h_ = gst_harness_new_with_element(element, "sink", "src");
    gst_object_unref(element);
    gst_harness_set_src_caps_str(h_, "test/x-frame");
  }
  ~MatcherHarness() { gst_harness_teardown(h_); }
  MatcherHarness(const MatcherHarness&) = delete;
  MatcherHarness& operator=(const MatcherHarness&) = delete;

  // Pushes a frame at `pts` ms (with a duration when `duration` is not NONE).
  void push(GstClockTime pts_ms, GstClockTime duration = GST_CLOCK_TIME_NONE) {
    GstBuffer* b = gst_buffer_new_allocate(nullptr, 1, nullptr);
    GST_BUFFER_PTS(b) = pts_ms * kMs;
    GST_BUFFER_DURATION(b) = duration;
    ASSERT_EQ(gst_harness_push(h_, b), GST_FLOW_OK);
  }
  void end() { ASSERT_TRUE(gst_harness_push_event(h_, gst_event_new_eos())); }

  // The next choice reported: where, and the chosen frame's PTS in ms (-1 for none).
  std::pair<Chosen, long> pull() {
    GstBuffer* b = gst_harness_pull(h_);
    if (!b)
      return {Chosen::kNone, -2};
    const std::pair<Chosen, long> r{
        Chosen(GST_BUFFER_OFFSET(b)),
        GST_BUFFER_PTS_IS_VALID(b) ? long(GST_BUFFER_PTS(b) / kMs) : -1};
    gst_buffer_unref(b);
    return r;
  }

 private:
  Matcher m_;
  GstHarness* h_;
};

// A step matching each of `references` (ms) in turn; a decided choice is reported and used up.
Step match_each(std::vector<GstClockTime> references) {
  return [references, i = std::size_t(0)](Matcher& m, bool more) mutable {
    if (i == references.size())
      return GST_FLOW_EOS;
    const InputChoice c = m.input.match(references[i] * kMs, kTolerance, more);
    if (c.wait)
      return GST_AGGREGATOR_FLOW_NEED_DATA;
    ++i;
    const GstFlowReturn ret = m.report(c);
    m.input.consume(c);
    return ret;
  };
}

using Report = std::pair<Chosen, long>;

}  // namespace

TEST(SlottedInput, FramesTooOldAreDroppedAndAFrameWhoseSuccessorCannotBeNearerIsTakenAtTheHead) {
  MatcherHarness h(match_each({100}));
  h.push(40, 30 * kMs);  // older than 100 - 10 ms: dropped
  h.push(70, 30 * kMs);
  h.push(95, 30 * kMs);  // the next frame starts at 125 or later: 95 is the nearest
  EXPECT_EQ(h.pull(), (Report{Chosen::kHead, 95}));
}

TEST(SlottedInput, AnEarlierFrameWaitsInTheSlotForItsSuccessor) {
  MatcherHarness h(match_each({100, 133}));
  h.push(95);   // no duration: the next frame may be nearer; held in the slot
  h.push(98);   // nearer: 95 dropped, 98 held
  h.push(104);  // farther: 98 is the match, 104 stays queued
  EXPECT_EQ(h.pull(), (Report{Chosen::kSlot, 98}));
  h.push(135);  // 104 is too old for 133; 135 is later than it, so nothing can be nearer
  EXPECT_EQ(h.pull(), (Report{Chosen::kHead, 135}));
}

TEST(SlottedInput, TheFramePeriodStandsInForAMissingDuration) {
  MatcherHarness h(match_each({100, 200}), 30 * kMs);
  h.push(95);   // the next frame comes at 125 or later: taken at once
  h.push(140);  // (without the period, 95 would have waited in the slot for this one)
  EXPECT_EQ(h.pull(), (Report{Chosen::kHead, 95}));
}

TEST(SlottedInput, AFrameTooLateIsNoMatchAndKeptForALaterReference) {
  MatcherHarness h(match_each({100, 120}));
  h.push(120);
  EXPECT_EQ(h.pull(), (Report{Chosen::kNone, -1}));
  EXPECT_EQ(h.pull(), (Report{Chosen::kHead, 120}));
}

TEST(SlottedInput, AtTheEndTheBestFrameSoFarIsTaken) {
  MatcherHarness h(match_each({100, 200}));
  h.push(95);  // waits in the slot for a nearer frame that never comes
  h.end();
  EXPECT_EQ(h.pull(), (Report{Chosen::kSlot, 95}));
  EXPECT_EQ(h.pull(), (Report{Chosen::kNone, -1}));  // nothing left for 200
}

TEST(SlottedInput, AParkedFrameLeavesTheQueueAndIsFirstFromTheSlot) {
  // First aggregate: the head frame is chosen and parked; second: first() finds it in the slot.
  MatcherHarness h([n = 0](Matcher& m, bool) mutable -> GstFlowReturn {
    InputChoice c = m.input.first();
    if (n++ == 0) {
      if (c.where != Chosen::kHead)
        return GST_FLOW_ERROR;
      m.input.park(c);
      if (c.where != Chosen::kSlot || !m.input.holds_frame())
        return GST_FLOW_ERROR;
      return GST_AGGREGATOR_FLOW_NEED_DATA;
    }
    const GstFlowReturn ret = m.report(c);
    m.input.consume(c);
    return ret;
  });
  h.push(10);
  h.push(20);  // queued once the first frame has left the queue for the slot
  EXPECT_EQ(h.pull(), (Report{Chosen::kSlot, 10}));
  EXPECT_EQ(h.pull(), (Report{Chosen::kHead, 20}));
}
