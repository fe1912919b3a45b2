#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/camera.h"

using ti::core::Camera;

namespace {

Camera test_camera() {
  Camera c;
  c.width = 320;
  c.height = 240;
  c.intrinsics = {260.0, 262.0, 161.5, 118.0};
  c.distortion = {-0.21, 0.05, 0.001, -0.0005, -0.004};
  // Looking from (2, 1.5, 0) towards the origin region, tilted.
  c.extrinsics.rotation = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
                              .toRotationMatrix();
  c.extrinsics.translation_m = {2.0, 1.5, -0.3};
  return c;
}

}  // namespace

TEST(Camera, ProjectsCameraCentreAxisToPrincipalPoint) {
  Camera c = test_camera();
  const Eigen::Vector3d on_axis = c.camera_to_world({0, 0, 2.0});
  const auto px = c.project(on_axis);
  ASSERT_TRUE(px.has_value());
  EXPECT_NEAR(px->x(), c.intrinsics.cx, 1e-9);
  EXPECT_NEAR(px->y(), c.intrinsics.cy, 1e-9);
}

TEST(Camera, PointsBehindTheCameraDoNotProject) {
  Camera c = test_camera();
  EXPECT_FALSE(c.project(c.camera_to_world({0.1, 0.1, -1.0})).has_value());
  EXPECT_FALSE(c.project(c.camera_to_world({0.1, 0.1, 0.0})).has_value());
}

TEST(Camera, UnprojectInvertsProjectOverTheWholeImage) {
  Camera c = test_camera();
  double worst_px = 0, worst_m = 0;
  for (double v = 0; v < c.height; v += 13.7) {
    for (double u = 0; u < c.width; u += 11.3) {
      const double depth = 1.0 + 0.01 * u;
      const Eigen::Vector3d world = c.unproject({u, v}, depth);
      EXPECT_NEAR(c.world_to_camera(world).z(), depth, 1e-9);
      const auto px = c.project(world);
      ASSERT_TRUE(px.has_value());
      worst_px = std::max(worst_px, (*px - Eigen::Vector2d(u, v)).norm());
      const Eigen::Vector3d again = c.unproject(*px, depth);
      worst_m = std::max(worst_m, (again - world).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-6);
  EXPECT_LT(worst_m, 1e-8);
}

TEST(Camera, UndistortMatchesTheModel) {
  Camera c = test_camera();
  // An ideal pixel near the corner, distorted by the model, must undistort back.
  const Eigen::Vector2d ideal(10.0, 12.0);
  const Eigen::Vector2d n((ideal.x() - c.intrinsics.cx) / c.intrinsics.fx,
                          (ideal.y() - c.intrinsics.cy) / c.intrinsics.fy);
  const Eigen::Vector2d d = c.distort_normalised(n);
  const Eigen::Vector2d distorted(d.x() * c.intrinsics.fx + c.intrinsics.cx,
                                  d.y() * c.intrinsics.fy + c.intrinsics.cy);
  EXPECT_GT((distorted - ideal).norm(), 1.0);  // the distortion is not negligible here
  EXPECT_LT((c.undistort(distorted) - ideal).norm(), 1e-6);
  Camera pinhole = c;
  pinhole.distortion = {};
  EXPECT_EQ(pinhole.undistort(distorted), distorted);
}

TEST(Camera, IsRotationRejectsReflectionsAndScale) {
  EXPECT_TRUE(ti::core::is_rotation(Eigen::Matrix3d::Identity()));
  EXPECT_TRUE(ti::core::is_rotation(test_camera().extrinsics.rotation));
  Eigen::Matrix3d reflect = Eigen::Matrix3d::Identity();
  reflect(0, 0) = -1;
  EXPECT_FALSE(ti::core::is_rotation(reflect));
  EXPECT_FALSE(ti::core::is_rotation(1.01 * Eigen::Matrix3d::Identity()));
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(1, 2) = NAN;
  EXPECT_FALSE(ti::core::is_rotation(nan));
}

TEST(Camera, InImageUsesPixelCentres) {
  Camera c = test_camera();
  EXPECT_TRUE(c.in_image({0, 0}));
  EXPECT_TRUE(c.in_image({319.4, 239.4}));
  EXPECT_FALSE(c.in_image({319.6, 10}));
  EXPECT_FALSE(c.in_image({-0.6, 10}));
}
