// lib/gst/studio_pose: a studio frame's pose meta sample, with and without the true surface.
#include "gst/studio_pose.h"

#include <gtest/gtest.h>

#include <memory>

namespace {

// A frame as Studio::render makes it, with distinct values in every field the sample takes.
ti::studio::StudioFrame frame() {
  ti::studio::StudioFrame f;
  f.posed.t_s = 2.5;
  f.posed.pose.root_position_m = Eigen::Vector3d(0.1, 0.9, -0.2);
  f.posed.pose.local_rotations = {Eigen::Quaterniond(0, 1, 0, 0), Eigen::Quaterniond::Identity()};
  f.posed.link_transforms = {Eigen::Isometry3d(Eigen::Translation3d(1, 2, 3)),
                             Eigen::Isometry3d::Identity()};
  f.posed.joint_positions_m = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6)};
  f.posed.positions = {Eigen::Vector3f(0, 1, 0), Eigen::Vector3f(1, 1, 0),
                       Eigen::Vector3f(0, 2, 0)};
  f.lit.rgb = {{10, 20, 30}, {40, 50, 60}, {270, 80, 90}};
  return f;
}

}  // namespace

TEST(StudioPose, TheFramesPoseAtItsPerformanceTime) {
  const ti::studio::StudioFrame f = frame();
  auto skeleton = std::make_shared<const ti::core::Skeleton>();
  const ti::gst::PoseSample s = ti::gst::studio_pose_sample(frame(), skeleton, nullptr);
  EXPECT_EQ(s.t_s, 2.5);
  EXPECT_EQ(s.skeleton, skeleton);
  EXPECT_EQ(s.pose.root_position_m, f.posed.pose.root_position_m);
  ASSERT_EQ(s.pose.local_rotations.size(), 2u);
  EXPECT_TRUE(s.pose.local_rotations[0].isApprox(f.posed.pose.local_rotations[0]));
  ASSERT_EQ(s.link_transforms.size(), 2u);
  EXPECT_TRUE(s.link_transforms[0].isApprox(f.posed.link_transforms[0]));
  EXPECT_EQ(s.joint_positions_m, f.posed.joint_positions_m);
  EXPECT_EQ(s.surface, nullptr);  // only with the triangles
}

TEST(StudioPose, WithTheTrianglesThePosedMeshAndItsLitColours) {
  const ti::studio::StudioFrame f = frame();
  auto triangles = std::make_shared<const std::vector<std::array<int, 3>>>(
      std::vector<std::array<int, 3>>{{0, 1, 2}});
  const ti::gst::PoseSample s = ti::gst::studio_pose_sample(frame(), nullptr, triangles);
  ASSERT_NE(s.surface, nullptr);
  EXPECT_EQ(s.surface->positions, f.posed.positions);
  EXPECT_EQ(s.surface->rgb, f.lit.rgb);
  EXPECT_EQ(s.surface->triangles, triangles);  // shared, not copied
  EXPECT_EQ(s.joint_positions_m, f.posed.joint_positions_m);
}
