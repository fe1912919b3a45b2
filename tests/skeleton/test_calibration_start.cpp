// Starting without a known pose (skeleton/calibration_start.h): the studio's performer in a
// T-pose and an A-pose, turned to face anywhere, measured from samples of its surface.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/tracking_sources.h"
#include "skeleton/calibration_start.h"
#include "studio/calibration_pose.h"
#include "studio/surface_samples.h"

namespace {

using ti::skeleton::StartPose;
using ti::studio::CalibrationPose;

// The performer in `pose` during the hold, turned by `heading_deg`, as 60,000 surface samples.
struct Sample {
  ti::core::PointCloud cloud;
  ti::studio::PosedBody truth;
  std::shared_ptr<ti::studio::Performer> performer;
};
Sample sample(CalibrationPose pose, double heading_deg, double t_s = 0.5) {
  ti::studio::StudioSettings settings;
  settings.start_pose = pose;
  Sample s;
  s.performer = ti::test::make_performer(settings);
  s.truth = s.performer->pose(t_s);
  s.cloud = ti::studio::sample_surface(s.performer->body(), s.truth, 60000, 3);
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(float(heading_deg * std::numbers::pi / 180), Eigen::Vector3f::UnitY())
          .toRotationMatrix();
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    s.cloud.set_position(i, turn * s.cloud.position(i));
  for (auto& j : s.truth.joint_positions_m)
    j = turn.cast<double>() * j;
  return s;
}

TEST(CalibrationStart, MeasuresTheSkeletonInATPoseAndAnAPose) {
  for (CalibrationPose pose : {CalibrationPose::kT, CalibrationPose::kA}) {
    for (double heading : {0.0, 130.0, 250.0}) {
      const Sample s = sample(pose, heading);
      const ti::skeleton::CalibrationStart fit = ti::skeleton::fit_calibration_pose(s.cloud);
      ASSERT_TRUE(fit.confident) << fit.reason;
      EXPECT_EQ(fit.seen, pose == CalibrationPose::kT ? StartPose::kT : StartPose::kA);
      const double d = std::remainder(fit.heading_deg - heading, 360.0);
      EXPECT_LT(std::abs(d), 2.0) << heading;
      EXPECT_NEAR(fit.height_m, 1.74, 0.03);
      EXPECT_GT(fit.explained, 0.9);
      // Joints by name (the template has the performer's link names and order).
      const auto joints = ti::core::joint_positions(
          fit.skeleton, ti::core::forward_kinematics(fit.skeleton, fit.pose));
      double sum = 0;
      for (int l = 0; l < fit.skeleton.size(); ++l) {
        const int t = s.performer->skeleton().find(fit.skeleton.links[l].name);
        ASSERT_GE(t, 0);
        sum += (joints[l] - s.truth.joint_positions_m[t]).norm();
      }
      // Measured: 14-18 mm (docs/tracking.md); a wrong heading or a mirrored body gives far more.
      EXPECT_LT(sum / fit.skeleton.size(), 0.03) << heading;
      // The arms' reach: shoulder to fingertip, from the cloud.
      for (const char* hand : {"hand_l", "hand_r"}) {
        const auto& fl = fit.skeleton.links[fit.skeleton.find(hand)];
        const auto& tl = s.performer->skeleton().links[s.performer->skeleton().find(hand)];
        const auto& fs =
            fit.skeleton.links[fit.skeleton.find(std::string("upper_arm") + (hand + 4))];
        const auto& ts =
            s.performer->skeleton()
                .links[s.performer->skeleton().find(std::string("upper_arm") + (hand + 4))];
        const double reach_fit = (fl.tip_rest_m - fs.joint_rest_m).norm();
        const double reach_true = (tl.tip_rest_m - ts.joint_rest_m).norm();
        EXPECT_NEAR(reach_fit / reach_true, 1.0, 0.05) << hand;
      }
    }
  }
}

TEST(CalibrationStart, SaysWhyWhenThePerformerIsNotInThePose) {
  ti::core::PointCloud empty;
  auto fit = ti::skeleton::fit_calibration_pose(empty);
  EXPECT_FALSE(fit.confident);
  EXPECT_NE(fit.reason.find("nobody"), std::string::npos) << fit.reason;

  // An A-pose when a T-pose is expected.
  ti::skeleton::CalibrationStartOptions t_only;
  t_only.pose = StartPose::kT;
  fit = ti::skeleton::fit_calibration_pose(sample(CalibrationPose::kA, 40).cloud, t_only);
  EXPECT_FALSE(fit.confident);
  EXPECT_NE(fit.reason.find("not a T-pose"), std::string::npos) << fit.reason;

  // In the middle of the tai-chi form (4 s after the lead-in): not a calibration pose.
  fit = ti::skeleton::fit_calibration_pose(sample(CalibrationPose::kT, 0, 6.5).cloud);
  EXPECT_FALSE(fit.confident) << "arms " << fit.arm_angle_deg[0] << ", " << fit.arm_angle_deg[1];
  EXPECT_FALSE(fit.reason.empty());
}

}  // namespace
