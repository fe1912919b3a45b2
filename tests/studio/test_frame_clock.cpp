#include "studio/frame_clock.h"

#include <gtest/gtest.h>

namespace ti::studio {
namespace {

TEST(FrameClock, FramesAtTheRate) {
  FrameClock c;
  c.set_rate(15, 1);
  EXPECT_EQ(c.time_ns(0), 0u);
  EXPECT_EQ(c.time_ns(1), 66666666u);  // rounded down
  EXPECT_EQ(c.time_ns(15), 1000000000u);
  EXPECT_EQ(frames_duration_ns(10, 15, 1), 666666666u);
  EXPECT_EQ(frames_duration_ns(10, 0, 1), 0u);
}

TEST(ClockSkew, RateAndOffsetOffThePipelinesClock) {
  EXPECT_EQ(ClockSkew{}.of(66666666u), 66666666u);
  const ClockSkew fast{.ppm = 1000, .offset_ns = 0};  // 1 ms a second fast
  EXPECT_EQ(fast.of(1000000000u), 1001000000u);
  EXPECT_EQ(fast.of(0), 0u);
  const ClockSkew slow_late{.ppm = -500, .offset_ns = 20000000};
  EXPECT_EQ(slow_late.of(2000000000u), 2019000000u);
  const ClockSkew early{.ppm = 0, .offset_ns = -20000000};
  EXPECT_FALSE(early.of(0));  // before the pipeline's time 0
  EXPECT_EQ(early.of(66666666u), 46666666u);
}

TEST(FrameClock, ARateChangeKeepsTimeGoingForwards) {
  FrameClock c;
  c.set_rate(10, 1);
  for (int i = 0; i < 5; ++i)
    c.advance();
  c.set_rate(20, 1);  // frame 5 keeps its 0.5 s
  EXPECT_EQ(c.time_ns(5), 500000000u);
  EXPECT_EQ(c.time_ns(6), 550000000u);
}

TEST(FrameClock, SeekToTheFirstFrameAtOrAfter) {
  FrameClock c;
  c.set_rate(10, 1);
  c.seek(250000000);
  EXPECT_EQ(c.next_frame(), 3u);
  c.seek(300000000);
  EXPECT_EQ(c.next_frame(), 3u);
  EXPECT_EQ(c.time_ns(3), 300000000u);
}

TEST(FrameClock, ASeekBeforeTheRateWaitsForIt) {
  FrameClock c;
  c.seek(1000000000);
  EXPECT_EQ(c.next_frame(), 0u);
  c.set_rate(15, 1);
  EXPECT_EQ(c.next_frame(), 15u);
}

// The empty studio until the performance begins, whose time then starts at 0.
TEST(SourceTime, TheEmptyStudioThenThePerformance) {
  const SourceTime before = source_time(500000000, 1000000000);
  EXPECT_TRUE(before.empty);
  EXPECT_EQ(before.t_s, 0.5);
  EXPECT_EQ(before.performance_s, 0);
  const SourceTime first = source_time(1000000000, 1000000000);
  EXPECT_FALSE(first.empty);
  EXPECT_EQ(first.t_s, 1.0);
  EXPECT_EQ(first.performance_s, 0);
  const SourceTime later = source_time(1750000000, 1000000000);
  EXPECT_FALSE(later.empty);
  EXPECT_EQ(later.t_s, 1.75);
  EXPECT_EQ(later.performance_s, 0.75);
  // Without empty frames the performance is the stream.
  EXPECT_FALSE(source_time(0, 0).empty);
  EXPECT_EQ(source_time(66666666, 0).performance_s, 0.066666666);
}

}  // namespace
}  // namespace ti::studio
