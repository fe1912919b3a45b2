// The articulated tracker (lib/skeleton/tracker.h) on the studio performer.
#include <gtest/gtest.h>

#include <cstdio>

#include "common/body_cloud.h"
#include "common/shared_data.h"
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

namespace {

TEST(Tracker, FollowsCmuMotionFromBodySamples) {
  for (const char* name : {"131_01.bvh", "131_02.bvh"}) {
    const auto path = ti::test::shared_data(std::filesystem::path("mocap/cmu") / name);
    TI_REQUIRE_SHARED_DATA(path);
    const auto skeleton = ti::studio::performer_skeleton();
    ti::studio::StudioSettings settings;
    settings.motion_path = path.string();
    const auto performance = ti::studio::make_performance(settings, skeleton);
    ti::studio::Performer performer(skeleton, ti::studio::shared_performer_body(),
                                    performance.motion);
    ArticulatedTracker tracker(skeleton);
    const int frames = int(std::min(60.0, *performance.motion->duration_s()) * 15);
    const auto s = ti::test::run_tracking(
        tracker, body_source(performer, 75000), frames, 15, 0.0, {},
        [&](int i, const ti::skeleton::TrackResult& r, const ti::test::TrackingFrame& f) {
          if (!std::getenv("TI_DEBUG_TRACK"))
            return;
          int worst = 0;
          double we = 0, sum = 0;
          for (int j = 0; j < skeleton.size(); ++j) {
            const double e = (r.joint_positions_m[j] - f.truth.joint_positions_m[j]).norm();
            sum += e;
            if (e > we) {
              we = e;
              worst = j;
            }
          }
          static std::vector<Eigen::Vector3d> prev1, prev2;
          double move = 0, pred = 0;
          if (prev2.size())
            for (int j = 0; j < skeleton.size(); ++j) {
              move = std::max(move, (f.truth.joint_positions_m[j] - prev1[j]).norm());
              pred =
                  std::max(pred, (f.truth.joint_positions_m[j] - (2 * prev1[j] - prev2[j])).norm());
            }
          prev2 = prev1;
          prev1 = f.truth.joint_positions_m;
          std::printf("move %5.1f pred %5.1f ", 1e3 * move, 1e3 * pred);
          std::printf("limbs %d/%d Etrue %.3g ", r.stats.limbs_searched, r.stats.limbs_found,
                      tracker.objective(f.truth.pose));
          std::printf(
              "%3d %s mean %5.1f worst %-12s %6.1f mm matched %.2f rms %.1f mm E %.3g->%.3g\n", i,
              ti::skeleton::state_name(r.state), 1e3 * sum / skeleton.size(),
              skeleton.links[worst].name.c_str(), 1e3 * we, r.stats.matched_fraction,
              1e3 * r.stats.rms_m, r.stats.errors.front(), r.stats.errors.back());
        });
    ti::test::print_summary(std::string(name) + ", body samples", s);
    std::printf(
        "  stages: subsample %.2f, correspondence %.2f, hierarchical %.2f, global %.2f ms\n",
        s.subsample_ms, s.correspondence_ms, s.hierarchical_ms, s.global_ms);
    EXPECT_LE(s.mean_m, 0.03);
    EXPECT_LE(s.p95_m, 0.06);
    EXPECT_TRUE(s.monotone);
  }
}

}  // namespace
