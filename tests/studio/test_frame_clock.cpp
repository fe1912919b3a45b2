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

}  // namespace
}  // namespace ti::studio
