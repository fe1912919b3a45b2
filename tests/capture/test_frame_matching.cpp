// choose_step(): which frame of a camera goes with a reference frame.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "capture/frame_matching.h"

using ti::capture::choose_step;
using ti::capture::MatchStep;
using ti::capture::TimedFrame;

namespace {

constexpr std::uint64_t kMs = 1000000;

TimedFrame at(double ms, std::optional<double> duration_ms = std::nullopt) {
  TimedFrame f;
  f.time_ns = std::uint64_t(ms * kMs);
  if (duration_ms)
    f.duration_ns = std::uint64_t(*duration_ms * kMs);
  return f;
}

// Runs the steps the way ticlustermux does over a camera's frames (all queued) for one reference
// frame; returns the index of the matched frame or -1, and how many frames were dropped.
struct Outcome {
  int matched = -1;
  int dropped = 0;
  bool waited = false;
};

Outcome run(std::uint64_t ref, std::uint64_t tol, const std::vector<TimedFrame>& frames,
            bool more_may_come) {
  Outcome out;
  int held = -1;
  std::size_t next = 0;
  for (int guard = 0; guard < 100; ++guard) {
    std::optional<TimedFrame> h, n;
    if (held >= 0)
      h = frames[held];
    if (next < frames.size())
      n = frames[next];
    switch (choose_step(ref, tol, h, n, more_may_come)) {
      case MatchStep::kTakeNext:
        held = int(next++);
        break;
      case MatchStep::kDropHeld:
        held = -1;
        ++out.dropped;
        break;
      case MatchStep::kMatch:
        out.matched = held;
        return out;
      case MatchStep::kNoMatch:
        return out;
      case MatchStep::kWait:
        out.waited = true;
        return out;
    }
  }
  ADD_FAILURE() << "no decision";
  return out;
}

}  // namespace

TEST(FrameMatching, TakesTheNearestFrameWithinTheTolerance) {
  const std::vector<TimedFrame> frames = {at(90), at(97), at(104), at(111)};
  const Outcome o = run(100 * kMs, 10 * kMs, frames, true);
  EXPECT_EQ(o.matched, 1);  // 3 ms away, nearer than 104 (4 ms)
  EXPECT_EQ(o.dropped, 1);  // 90 (10 ms away) gives way to the nearer 97
}

TEST(FrameMatching, OlderFramesAreDroppedAndLaterOnesKept) {
  // Nothing within 5 ms of 100: 80 and 90 are dropped, 120 stays for a later reference frame.
  const std::vector<TimedFrame> frames = {at(80), at(90), at(120)};
  const Outcome o = run(100 * kMs, 5 * kMs, frames, true);
  EXPECT_EQ(o.matched, -1);
  EXPECT_EQ(o.dropped, 2);
  EXPECT_FALSE(o.waited);
  EXPECT_EQ(choose_step(100 * kMs, 5 * kMs, at(120), std::nullopt, true), MatchStep::kNoMatch);
}

TEST(FrameMatching, ExactlyAtTheToleranceMatches) {
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(110)}, false).matched, 0);
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(90)}, false).matched, 0);
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(111)}, false).matched, -1);
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(89)}, false).matched, -1);
}

TEST(FrameMatching, AnEarlierFrameWaitsForTheNextUnlessItsDurationRulesItOut) {
  // 98 ms is 2 ms early; a next frame could start at 99 and be nearer: wait for it.
  EXPECT_TRUE(run(100 * kMs, 10 * kMs, {at(98)}, true).waited);
  // With a 66 ms duration the next frame starts at 164 or later: 98 is the match now.
  const Outcome o = run(100 * kMs, 10 * kMs, {at(98, 66)}, true);
  EXPECT_FALSE(o.waited);
  EXPECT_EQ(o.matched, 0);
  // A frame at or after the reference frame cannot be beaten by a later one.
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(103)}, true).matched, 0);
  // At the end of the stream (or a live timeout) the best frame so far is taken.
  EXPECT_EQ(run(100 * kMs, 10 * kMs, {at(98)}, false).matched, 0);
}

TEST(FrameMatching, NothingQueuedWaitsOrGivesUp) {
  EXPECT_EQ(choose_step(100 * kMs, kMs, std::nullopt, std::nullopt, true), MatchStep::kWait);
  EXPECT_EQ(choose_step(100 * kMs, kMs, std::nullopt, std::nullopt, false), MatchStep::kNoMatch);
}

TEST(FrameMatching, EqualDistancesKeepTheEarlierFrame) {
  const Outcome o = run(100 * kMs, 10 * kMs, {at(96), at(104)}, true);
  EXPECT_EQ(o.matched, 0);
  EXPECT_EQ(o.dropped, 0);
}

TEST(FrameMatching, ATwiceFasterCameraContributesEveryOtherFrame) {
  // Reference at 15 frames/s, the other camera at 30 frames/s, 1 ms behind.
  std::vector<TimedFrame> frames;
  for (int i = 0; i < 8; ++i)
    frames.push_back(at(i * 33.333333 + 1));
  const Outcome o = run(66666666, 10 * kMs, frames, true);
  EXPECT_EQ(o.matched, 2);
  EXPECT_EQ(o.dropped, 2);
}
