// The articulated tracker (lib/skeleton/tracker.h) on the studio performer.
#include <gtest/gtest.h>

#include <cstdio>

#include "common/body_cloud.h"
#include "common/tracking_run.h"
#include "skeleton/tracker.h"
#include "studio/performer_skeleton.h"
#include "studio/studio.h"
#include "studio/tai_chi.h"

namespace {

using ti::skeleton::ArticulatedTracker;

ti::test::FrameSource body_source(const ti::studio::Performer& performer, std::size_t points) {
  return [&performer, points](int frame, double t) {
    ti::test::TrackingFrame f;
    f.truth = performer.pose(t);
    f.cloud = ti::test::sample_body(f.truth, performer.body(), points, 1000 + std::uint64_t(frame));
    return f;
  };
}

TEST(Tracker, FollowsTheProceduralFormFromBodySamples) {
  const auto skeleton = ti::studio::performer_skeleton();
  const auto body = ti::studio::shared_performer_body();
  ti::studio::Performer performer(skeleton, body,
                                  std::make_shared<ti::studio::TaiChiMotion>(skeleton));
  ArticulatedTracker tracker(skeleton);
  const auto s = ti::test::run_tracking(tracker, body_source(performer, 75000), 300, 15, 0.0);
  ti::test::print_summary("tai chi, body samples", s);
  EXPECT_LE(s.mean_m, 0.03);
  EXPECT_LE(s.p95_m, 0.06);
  EXPECT_TRUE(s.monotone);
  EXPECT_EQ(s.lost, 0);
}

}  // namespace
