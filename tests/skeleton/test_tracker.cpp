// The articulated tracker (lib/skeleton/tracker.h) on studio performances, against the true pose.
// The bounds: mean joint error at most 3 cm, 95th percentile at most 6 cm, no drift.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string_view>

#include "common/shared_data.h"
#include "common/tracking_sources.h"
#include "core/error.h"
#include "skeleton/tracker.h"

namespace {

using ti::skeleton::ArticulatedTracker;
using ti::skeleton::TrackState;

ti::studio::StudioSettings tai_chi() {
  return {};
}

ti::studio::StudioSettings cmu(const char* name) {
  ti::studio::StudioSettings s;
  s.motion_path = ti::test::shared_data(std::filesystem::path("mocap/cmu") / name).string();
  return s;
}

// One link, a bar from 0.5 to 0.8 m up the y axis, 5 cm thick; and its surface from bottom_m to
// top_m, a point every 4 mm along and 80 around.
ti::core::Skeleton bar_skeleton() {
  ti::core::Skeleton bar;
  bar.links.push_back({"bar", -1, {0, 0.5, 0}, {0, 0.8, 0}, 0.05});
  return bar;
}

ti::core::PointCloud cylinder(double bottom_m, double top_m) {
  ti::core::PointCloud c;
  for (double y = bottom_m; y <= top_m + 1e-9; y += 0.004)
    for (int k = 0; k < 80; ++k) {
      const double a = 2 * M_PI * k / 80;
      c.push_back(Eigen::Vector3f(float(0.05 * std::cos(a)), float(y), float(0.05 * std::sin(a))),
                  {128, 128, 128});
    }
  return c;
}

// How much the objective at the bar's rest pose rises from the cloud `first` (the model's) to
// `second`, with options `o`, the reliability weights off and every point of the cloud counting
// as support of any model point near it (so that the rise is the matches' alone).
double objective_rise(ti::skeleton::TrackerOptions o, const ti::core::PointCloud& first,
                      const ti::core::PointCloud& second) {
  o.reliability_rate = 0;
  o.exclusive_support = false;
  const ti::core::Skeleton bar = bar_skeleton();
  const ti::core::Pose rest = ti::core::Pose::rest(bar);
  ArticulatedTracker tracker(bar, o);
  tracker.initialise(first, rest, 0);
  tracker.track(first, 1 / 15.0);
  const double before = tracker.objective(rest);
  tracker.track(second, 2 / 15.0);
  return tracker.objective(rest) - before;
}

// 1000 frames (67 s) of the procedural form: accurate throughout, never lost, and the error of
// the last second is no larger than the first's: no drift. Every frame's objective only falls.
TEST(Tracker, FollowsTheProceduralFormFor1000FramesWithoutDrift) {
  const auto performer = ti::test::make_performer(tai_chi());
  ArticulatedTracker tracker(performer->skeleton());
  const auto s =
      ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), 1000, 15, 0.0);
  ti::test::print_summary("tai chi, body samples", s);
  EXPECT_LE(s.mean_m, 0.03);
  EXPECT_LE(s.p95_m, 0.06);
  EXPECT_LE(s.last_second_mean_m, 0.03);
  EXPECT_TRUE(s.monotone);
  EXPECT_EQ(s.lost, 0);
}

// global_max_rejections ends the Levenberg-Marquardt fit early: fewer correspondence passes per
// frame, the slow form still followed, E still never rising; a negative count is refused.
TEST(Tracker, EndsTheGlobalFitAfterRejectedStepsInARow) {
  const auto performer = ti::test::make_performer(tai_chi());
  auto run = [&](int max_rejections) {
    ti::skeleton::TrackerOptions o;
    o.global_max_rejections = max_rejections;
    ArticulatedTracker tracker(performer->skeleton(), o);
    return ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), 30, 15, 0.0);
  };
  const auto all = run(0), early = run(1);
  ti::test::print_summary("tai chi, every global step", all);
  ti::test::print_summary("tai chi, ending after a rejected step", early);
  EXPECT_LT(early.passes, all.passes);
  EXPECT_LE(early.mean_m, 0.03);
  EXPECT_LE(early.p95_m, 0.06);
  EXPECT_TRUE(early.monotone);
  ti::skeleton::TrackerOptions bad;
  bad.global_max_rejections = -1;
  EXPECT_THROW(ArticulatedTracker(performer->skeleton(), bad), ti::core::Error);
}

// The CMU clips (subject 131 walking, starting and stopping, with fast leg swings and a deep
// crouch: feet move up to 36 cm between frames at 15 frames/s).
TEST(Tracker, FollowsCmuMotion) {
  struct Case {
    const char* name;
    double max_mean_m, max_p95_m;
  };
  for (const Case& c : {Case{"131_02.bvh", 0.03, 0.06}, Case{"131_01.bvh", 0.03, 0.06}}) {
    const auto settings = cmu(c.name);
    TI_REQUIRE_SHARED_DATA(settings.motion_path);
    const auto performer = ti::test::make_performer(settings);
    ArticulatedTracker tracker(performer->skeleton());
    const int frames = int(*performer->motion().duration_s() * 15);
    // The torso never turns further from the first frame than the tracker's limit.
    const int torso[] = {performer->skeleton().require("spine", "test"),
                         performer->skeleton().require("chest", "test")};
    const std::vector<Eigen::Quaterniond> first = performer->pose(0).pose.local_rotations;
    const double limit = tracker.options().torso_max_angle_deg * M_PI / 180 + 1e-6;
    double widest = 0;
    const auto s = ti::test::run_tracking(
        tracker, ti::test::body_source(*performer, 75000), frames, 15, 0, {},
        [&](int, const ti::skeleton::TrackResult& r, const ti::test::TrackingFrame&) {
          for (const int l : torso)
            widest = std::max(widest, first[l].angularDistance(r.pose.local_rotations[l]));
        });
    ti::test::print_summary(std::string(c.name) + ", body samples", s);
    EXPECT_LE(s.mean_m, c.max_mean_m) << c.name;
    EXPECT_LE(s.p95_m, c.max_p95_m) << c.name;
    EXPECT_TRUE(s.monotone) << c.name;
    EXPECT_LE(widest, limit) << c.name;
  }
}

// The same clips on another body, which the tracker was not tuned on: MakeHuman's base mesh
// (../shared/data/body/makehuman, its own skeleton and proportions), from body samples and, for
// 131_02, from the 12 clusters' fused true depth.
TEST(Tracker, FollowsCmuMotionOnTheMakeHumanBody) {
  const std::filesystem::path makehuman = ti::test::shared_data("body/makehuman");
  TI_REQUIRE_SHARED_DATA(makehuman / "base.obj");
  for (const char* name : {"131_02.bvh", "131_01.bvh"}) {
    auto settings = cmu(name);
    TI_REQUIRE_SHARED_DATA(settings.motion_path);
    settings.body = makehuman.string();
    const auto performer = ti::test::make_performer(settings);
    const int frames = int(*performer->motion().duration_s() * 15);
    ArticulatedTracker tracker(performer->skeleton());
    const auto s =
        ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), frames, 15, 0);
    ti::test::print_summary(std::string(name) + ", MakeHuman, body samples", s);
    EXPECT_LE(s.mean_m, 0.03) << name;
    EXPECT_LE(s.p95_m, 0.06) << name;
    EXPECT_TRUE(s.monotone) << name;
    if (std::string_view(name) != "131_02.bvh")
      continue;
    ti::test::StudioViews views(settings);
    ArticulatedTracker fused(performer->skeleton());
    const auto f =
        ti::test::run_tracking(fused, ti::test::fused_truth_source(views), frames, 15, 0);
    ti::test::print_summary(std::string(name) + ", MakeHuman, fused true depth", f);
    EXPECT_LE(f.mean_m, 0.03) << name;
    EXPECT_LE(f.p95_m, 0.06) << name;
    EXPECT_TRUE(f.monotone) << name;
  }
}

// Started mid-clip, in a crouch: the first frame's residuals are those of the model it was made
// from, far below any later frame's, and must not make every later frame count as lost.
TEST(Tracker, FollowsCmuMotionFromAStartMidClip) {
  const auto settings = cmu("131_01.bvh");
  TI_REQUIRE_SHARED_DATA(settings.motion_path);
  const auto performer = ti::test::make_performer(settings);
  ArticulatedTracker tracker(performer->skeleton());
  const double t0 = 2.8;
  const int frames = int((*performer->motion().duration_s() - t0) * 15);
  const auto s =
      ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), frames, 15, t0);
  ti::test::print_summary("131_01.bvh from 2.8 s, body samples", s);
  EXPECT_LE(s.mean_m, 0.03);
  EXPECT_LE(s.p95_m, 0.06);
  EXPECT_LE(s.lost, 2);
}

// The tunic lags the hips and swings as the performer walks: the thighs' model points it covers
// lose reliability, while the links that move rigidly keep theirs.
TEST(Tracker, ModelPointsThatDoNotFollowTheirLinkLoseReliability) {
  const auto settings = cmu("131_02.bvh");
  TI_REQUIRE_SHARED_DATA(settings.motion_path);
  const auto performer = ti::test::make_performer(settings);
  ArticulatedTracker tracker(performer->skeleton());
  const int frames = int(*performer->motion().duration_s() * 15);
  ti::test::run_tracking(tracker, ti::test::body_source(*performer, 75000), frames, 15, 0);
  // The fraction of a link's model points trusted less than half.
  auto distrusted = [&](const char* name) {
    const std::vector<float>& w = tracker.reliability(performer->skeleton().require(name, "test"));
    const auto low = std::count_if(w.begin(), w.end(), [](float x) { return x < 0.5f; });
    return w.empty() ? 0.0 : double(low) / double(w.size());
  };
  for (const char* name : {"thigh_l", "thigh_r"}) {
    std::printf("%s: %.1f %% of the model distrusted\n", name, 100 * distrusted(name));
    EXPECT_GT(distrusted(name), 0.05) << name;
  }
  for (const char* name : {"chest", "head", "upper_arm_l", "forearm_r", "shin_l"}) {
    std::printf("%s: %.1f %% of the model distrusted\n", name, 100 * distrusted(name));
    EXPECT_LT(distrusted(name), 0.02) << name;
  }
}

// A point in the plane of a model point but past the model's edge is charged its distance along
// the plane beyond the slack: a cylinder that grows 4 cm past its model's end costs more, and
// with no slack (plane only) it costs next to nothing.
TEST(Tracker, ChargesPointsPastTheEdgeOfAModel) {
  double added[2] = {0, 0};
  for (int with_slack = 0; with_slack < 2; ++with_slack) {
    ti::skeleton::TrackerOptions o;
    o.slack_m = with_slack ? 0.015 : 0;
    added[with_slack] = objective_rise(o, cylinder(0.5, 0.8), cylinder(0.5, 0.84));
  }
  std::printf("4 cm past the end adds %.2e without slack, %.2e with\n", added[0], added[1]);
  EXPECT_GT(added[1], 1e-3);
  EXPECT_LT(added[0], 0.2 * added[1]);
}

// The 12 clusters' true depth fused as tifuse does (what the camera rig sees, not the whole
// surface).
TEST(Tracker, FollowsFusedGroundTruthClouds) {
  ti::test::StudioViews views;
  ArticulatedTracker tracker(views.studios[0]->performer().skeleton());
  const auto s = ti::test::run_tracking(tracker, ti::test::fused_truth_source(views), 60, 15, 2.0);
  ti::test::print_summary("tai chi, fused true depth", s);
  EXPECT_LE(s.mean_m, 0.03);
  EXPECT_LE(s.p95_m, 0.06);
  EXPECT_TRUE(s.monotone);
  EXPECT_EQ(s.lost, 0);
}

// titrinocular's depth fused: noisier (8 mm median surface error), with holes.
TEST(Tracker, FollowsFusedStereoClouds) {
  ti::test::StudioViews views;
  ArticulatedTracker tracker(views.studios[0]->performer().skeleton());
  const auto s = ti::test::run_tracking(tracker, ti::test::fused_stereo_source(views), 40, 15, 2.0);
  ti::test::print_summary("tai chi, fused titrinocular depth", s);
  EXPECT_LE(s.mean_m, 0.03);
  EXPECT_LE(s.p95_m, 0.06);
  EXPECT_TRUE(s.monotone);
}

// Deliberately corrupted frames: random points and an empty cloud are reported lost without
// moving the skeleton; a frame where the performer is 1.5 m away is lost or found by the search
// (not tracked: a person cannot get there in a frame). Tracking is good again right after each.
// Later the whole scene turns 90 degrees and moves 40 cm for good: the search finds the
// performer again.
TEST(Tracker, DetectsCorruptedFramesAndRecovers) {
  const auto performer = ti::test::make_performer(tai_chi());
  ArticulatedTracker tracker(performer->skeleton());
  const Eigen::Isometry3d moved =
      Eigen::Translation3d(0.4, 0, 0.1) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  const int kMoveFrom = 70;
  auto source = [&](int frame, double t) {
    ti::test::TrackingFrame f = ti::test::body_source(*performer, 75000)(frame, t);
    if (frame >= kMoveFrom) {
      for (std::size_t i = 0; i < f.cloud.size(); ++i)
        f.cloud.set_position(i, (moved * f.cloud.position(i).cast<double>()).cast<float>());
      for (auto& j : f.truth.joint_positions_m)
        j = moved * j;
    }
    return f;
  };
  std::mt19937 rng(7);
  auto corrupt = [&](int frame, ti::core::PointCloud& cloud) {
    if (frame == 30) {  // noise filling the workspace
      std::uniform_real_distribution<float> u(-1, 1);
      for (std::size_t i = 0; i < cloud.size(); ++i)
        cloud.set_position(i, {u(rng), 1.25f + 1.25f * u(rng), u(rng)});
      return true;
    }
    if (frame == 31) {
      cloud.clear();
      return true;
    }
    if (frame == 50) {  // everything 1.5 m away
      for (std::size_t i = 0; i < cloud.size(); ++i)
        cloud.set_position(i, cloud.position(i) + Eigen::Vector3f(1.5f, 0, 0));
      return true;
    }
    return false;
  };
  std::vector<TrackState> states(120);
  std::vector<double> errors(120, 0);
  const auto s = ti::test::run_tracking(
      tracker, source, 120, 15, 0.0, corrupt,
      [&](int i, const ti::skeleton::TrackResult& r, const ti::test::TrackingFrame& f) {
        states[i] = r.state;
        errors[i] = ti::test::joint_error_m(r.joint_positions_m, f.truth.joint_positions_m);
      });
  ti::test::print_summary("tai chi with corrupted frames", s);
  for (int i : {30, 31})
    EXPECT_EQ(states[i], TrackState::kLost) << "frame " << i;
  EXPECT_NE(states[50], TrackState::kTracking);
  EXPECT_EQ(states[32], TrackState::kRecovered);
  EXPECT_EQ(states[51], TrackState::kRecovered);
  EXPECT_LT(errors[32], 0.03);
  EXPECT_LT(errors[51], 0.03);
  // The move: lost at most a few frames, then found.
  int found = -1;
  for (int i = kMoveFrom; i < 120 && found < 0; ++i)
    if (states[i] != TrackState::kLost && errors[i] < 0.03)
      found = i;
  std::printf("moved at frame %d, found again at frame %d\n", kMoveFrom, found);
  EXPECT_GE(found, kMoveFrom);
  EXPECT_LE(found, kMoveFrom + 3);
  for (int i = std::max(found, kMoveFrom); i < 120; ++i)
    EXPECT_LT(errors[i], 0.03) << "frame " << i;
  for (int i = 1; i < kMoveFrom; ++i)
    if (i != 30 && i != 31 && i != 50) {
      EXPECT_LT(errors[i], 0.03) << "frame " << i;
    }
  EXPECT_TRUE(s.monotone);
}

TEST(Tracker, RefusesToTrackBeforeInitialisation) {
  ArticulatedTracker tracker(ti::studio::performer_skeleton());
  EXPECT_THROW(tracker.track(ti::core::PointCloud(10), 0), ti::core::Error);
}

TEST(Tracker, AnEmptyFirstFrameIsAnError) {
  ArticulatedTracker tracker(ti::studio::performer_skeleton());
  const auto skeleton = ti::studio::performer_skeleton();
  EXPECT_THROW(tracker.initialise(ti::core::PointCloud(), ti::core::Pose::rest(skeleton)),
               ti::core::Error);
}

// The labels handed back per point are the links' (checked against segmentation with the true
// pose on most points).
TEST(Tracker, LabelsEveryPointWithItsLink) {
  const auto performer = ti::test::make_performer(tai_chi());
  ArticulatedTracker tracker(performer->skeleton());
  const auto source = ti::test::body_source(*performer, 75000);
  ti::test::TrackingFrame f0 = source(0, 0);
  tracker.initialise(f0.cloud, f0.truth.pose, 0);
  ti::test::TrackingFrame f1 = source(1, 1 / 15.0);
  tracker.track(f1.cloud, 1 / 15.0);
  std::vector<std::int8_t> labels;
  tracker.last_labels(labels);
  ASSERT_EQ(labels.size(), f1.cloud.size());
  const auto seg =
      ti::skeleton::segment_points(f1.cloud, performer->skeleton(), f1.truth.link_transforms);
  std::size_t agree = 0, labelled = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    labelled += labels[i] >= 0;
    agree += seg.link[i] >= 0 && labels[i] == seg.link[i];
  }
  std::printf("%zu of %zu points labelled, %.1f %% as the true segmentation\n", labelled,
              labels.size(), 100.0 * double(agree) / double(labels.size()));
  EXPECT_GT(double(labelled), 0.85 * double(labels.size()));
  EXPECT_GT(double(agree), 0.8 * double(labels.size()));
}

// A link lying on points that another link explains is charged for its model as if nothing were
// seen there: a horizontal bar swung down onto the vertical bar it hangs from (whose points the
// vertical bar's model explains as well as the arm's: the nearer model wins each point, so the
// two split them) raises the objective by a good part of the arm's samples' charge more than
// when any point near counts as support.
TEST(Tracker, ChargesALinkLyingOnAnotherLinksPoints) {
  ti::core::Skeleton t;
  t.links.push_back({"post", -1, {0, 0.5, 0}, {0, 0.8, 0}, 0.05});
  t.links.push_back({"arm", 0, {0, 0.8, 0}, {0.3, 0.8, 0}, 0.05});
  ti::core::PointCloud cloud = cylinder(0.5, 0.8);
  for (double x = 0.06; x <= 0.3 + 1e-9; x += 0.004)
    for (int k = 0; k < 80; ++k) {
      const double a = 2 * M_PI * k / 80;
      cloud.push_back(
          Eigen::Vector3f(float(x), float(0.8 + 0.05 * std::cos(a)), float(0.05 * std::sin(a))),
          {128, 128, 128});
    }
  const ti::core::Pose rest = ti::core::Pose::rest(t);
  ti::core::Pose down = rest;  // the arm along the post
  down.local_rotations[1] =
      Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()));
  double rise[2] = {0, 0};
  std::size_t samples = 0;
  for (int exclusive = 0; exclusive < 2; ++exclusive) {
    ti::skeleton::TrackerOptions o;
    o.reliability_rate = 0;
    o.exclusive_support = exclusive == 1;
    ArticulatedTracker tracker(t, o);
    tracker.initialise(cloud, rest, 0);
    tracker.track(cloud, 1 / 15.0);
    rise[exclusive] = tracker.objective(down) - tracker.objective(rest);
    samples = tracker.model().links[1].sample.size();
  }
  const double unexplained = 0.01 * (0.2 - 0.005);
  std::printf(
      "the arm on the post: E rises %.3f with any support, %.3f with its own (%zu samples)\n",
      rise[0], rise[1], samples);
  EXPECT_GT(rise[0], 0);  // the arm's own points are unexplained either way
  EXPECT_GT(rise[1] - rise[0], 0.25 * double(samples) * 0.1 * unexplained);
}

// A model part with nothing observed near it costs a fraction of an unexplained point per
// sampled model point: the top half of the bar taken out of the cloud raises the objective at
// the bar's true pose by about that, and by nothing when the fraction is 0.
TEST(Tracker, ChargesModelPartsWithNothingObservedNearThem) {
  double rise[2] = {0, 0};
  for (int charged = 0; charged < 2; ++charged) {
    ti::skeleton::TrackerOptions o;
    o.uncovered_fraction = charged ? 0.1 : 0;
    rise[charged] = objective_rise(o, cylinder(0.5, 0.8), cylinder(0.5, 0.65));
  }
  // One sampled model point per coarse voxel.
  ArticulatedTracker tracker(bar_skeleton());
  tracker.initialise(cylinder(0.5, 0.8), ti::core::Pose::rest(bar_skeleton()), 0);
  const std::size_t samples = tracker.model().links[0].sample.size();
  // The unexplained cost is the Huber cost of the coarse reach (20 cm, Huber 1 cm).
  const double unexplained = 0.01 * (0.2 - 0.005);
  std::printf("half the bar missing: E rises %.2e without the charge, %.2e with (%zu samples)\n",
              rise[0], rise[1], samples);
  EXPECT_LT(std::abs(rise[0]), 1e-4);
  // Roughly the upper half of the samples, less those within a cell of the remaining points.
  EXPECT_GT(rise[1], 0.2 * double(samples) * 0.1 * unexplained);
  EXPECT_LT(rise[1], 0.6 * double(samples) * 0.1 * unexplained);
}

}  // namespace
