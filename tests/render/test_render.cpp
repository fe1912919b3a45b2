// lib/render: the virtual camera, point splatting and the skeleton overlay, against cases worked
// out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "render/splat_renderer.h"
#include "render/view_camera.h"

namespace {

using ti::core::PointCloud;
using ti::core::Rgb8;
using namespace ti::render;

// A camera 2 m in front of (0, 1, 0) on +z, 90 degrees of view: on a 100x100 image the focal
// length is 50 pixels and the target is at pixel (50, 50).
ViewCamera front() {
  ViewCamera c;
  c.azimuth_deg = 0;
  c.elevation_deg = 0;
  c.distance_m = 2;
  c.fov_deg = 90;
  c.target_m = {0, 1, 0};
  return c;
}

RenderSettings small(double spacing_m) {
  RenderSettings s;
  s.width = s.height = 100;
  s.point_spacing_m = spacing_m;
  s.splat_scale = 1;
  s.background = {1, 2, 3};
  return s;
}

Rgb8 pixel(const Image& im, int x, int y) {
  const std::size_t i = std::size_t(y) * std::size_t(im.width) + std::size_t(x);
  return {im.rgb[3 * i], im.rgb[3 * i + 1], im.rgb[3 * i + 2]};
}

TEST(ViewCamera, ProjectsByHand) {
  const Projector p(front(), 100, 100);
  EXPECT_DOUBLE_EQ(p.focal_px(), 50);
  const Eigen::Vector3d eye = eye_position(front());
  EXPECT_NEAR((eye - Eigen::Vector3d(0, 1, 2)).norm(), 0, 1e-12);
  // x right, y down: a point up and to the right lands above and right of the centre.
  const Eigen::Vector3d c = p.to_camera({0.5, 1.5, 0});
  EXPECT_NEAR((c - Eigen::Vector3d(0.5, -0.5, 2)).norm(), 0, 1e-12);
  const Eigen::Vector2d px = p.to_pixel(c);
  EXPECT_NEAR(px.x(), 62.5, 1e-9);
  EXPECT_NEAR(px.y(), 37.5, 1e-9);
  // Azimuth 90: the eye on +x looking towards -x, so -z is to the right.
  ViewCamera side = front();
  side.azimuth_deg = 90;
  EXPECT_NEAR((eye_position(side) - Eigen::Vector3d(2, 1, 0)).norm(), 0, 1e-12);
  const Eigen::Vector3d s = Projector(side, 100, 100).to_camera({0, 1, -0.5});
  EXPECT_NEAR((s - Eigen::Vector3d(0.5, 0, 2)).norm(), 0, 1e-12);
  // Elevation 90 (straight down) still has a well-defined image.
  ViewCamera top = front();
  top.elevation_deg = 90;
  const Eigen::Vector3d t = Projector(top, 100, 100).to_camera({0, 1, 0});
  EXPECT_NEAR((t - Eigen::Vector3d(0, 0, 2)).norm(), 0, 1e-9);
}

TEST(ViewCamera, SixViewsAreSixtyDegreesApart) {
  ViewCamera base = front();
  base.azimuth_deg = 15;
  const auto v = six_views(base);
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(v[i].azimuth_deg, 15 + 60 * i);
    EXPECT_EQ(v[i].distance_m, base.distance_m);
  }
}

TEST(ViewCamera, BadCamerasAreErrors) {
  ViewCamera c = front();
  EXPECT_THROW(Projector(c, 0, 10), ti::core::Error);
  c.fov_deg = 0;
  EXPECT_THROW(Projector(c, 10, 10), ti::core::Error);
  c = front();
  c.distance_m = -1;
  EXPECT_THROW(Projector(c, 10, 10), ti::core::Error);
  c = front();
  c.azimuth_deg = std::nan("");
  EXPECT_THROW(Projector(c, 10, 10), ti::core::Error);
}

TEST(SplatRenderer, ASplatCoversThePixelsWhoseCentresItHolds) {
  // Spacing 0.12 m at 2 m with f = 50 px: a splat of 3 x 3 pixels. The point projects to
  // (50.2, 50.2), so the splat spans [48.7, 51.7) and holds the centres of pixels 49, 50, 51.
  PointCloud cloud;
  cloud.push_back({0.2f * 2 / 50, 1 - 0.2f * 2 / 50, 0}, {200, 100, 50});
  Image im;
  const RenderStats st = render_cloud(cloud, front(), small(0.12), im);
  EXPECT_EQ(st.drawn, 1u);
  EXPECT_EQ(st.splat_px_at_target, 3);
  EXPECT_EQ(im.covered_pixels(), 9u);
  for (int y = 48; y <= 52; ++y)
    for (int x = 48; x <= 52; ++x) {
      const bool inside = x >= 49 && x <= 51 && y >= 49 && y <= 51;
      EXPECT_EQ(pixel(im, x, y), (inside ? Rgb8{200, 100, 50} : Rgb8{1, 2, 3})) << x << "," << y;
      const std::size_t i = std::size_t(y) * 100 + std::size_t(x);
      if (inside)
        EXPECT_FLOAT_EQ(im.depth_m[i], 2.0f);
      else
        EXPECT_FALSE(im.covered(i));
    }
}

TEST(SplatRenderer, TheNearestPointWinsWhateverTheOrder) {
  for (int order = 0; order < 2; ++order) {
    PointCloud cloud;
    const Eigen::Vector3f near(0, 1, 0.5f), far(0, 1, -0.5f);
    cloud.push_back(order ? near : far, order ? Rgb8{255, 0, 0} : Rgb8{0, 0, 255});
    cloud.push_back(order ? far : near, order ? Rgb8{0, 0, 255} : Rgb8{255, 0, 0});
    Image im;
    render_cloud(cloud, front(), small(0.01), im);
    // Both project to (50, 50); a one-pixel splat there holds the centre (49.5, 49.5).
    EXPECT_EQ(im.covered_pixels(), 1u);
    EXPECT_EQ(pixel(im, 49, 49), (Rgb8{255, 0, 0})) << order;
    EXPECT_FLOAT_EQ(im.depth_m[49 * 100 + 49], 1.5f);
  }
}

TEST(SplatRenderer, SkipsPointsBehindTheCameraOutsideTheImageAndNotFinite) {
  PointCloud cloud;
  cloud.push_back({0, 1, 3}, {9, 9, 9});   // behind the eye (z = 2)
  cloud.push_back({50, 1, 0}, {9, 9, 9});  // far to the right
  cloud.push_back({std::nanf(""), 1, 0}, {9, 9, 9});
  Image im;
  const RenderStats st = render_cloud(cloud, front(), small(0.01), im);
  EXPECT_EQ(st.drawn, 0u);
  EXPECT_EQ(im.covered_pixels(), 0u);
  EXPECT_EQ(pixel(im, 0, 0), (Rgb8{1, 2, 3}));
}

TEST(SplatRenderer, SplatsShrinkWithDistanceAndAreClipped) {
  PointCloud cloud;
  cloud.push_back({0, 1, 1}, {255, 255, 255});  // 1 m from the eye: twice the size
  RenderSettings s = small(0.12);
  Image im;
  render_cloud(cloud, front(), s, im);
  EXPECT_EQ(im.covered_pixels(), 36u);  // 50 * 0.12 / 1 = 6 pixels
  s.max_splat_px = 4;
  render_cloud(cloud, front(), s, im);
  EXPECT_EQ(im.covered_pixels(), 16u);
}

TEST(SplatRenderer, EstimatesThePointSpacingOfASurface) {
  // A 1 m x 1 m plane sampled every 5 mm, tilted; and a sphere of radius 0.3 m sampled at about
  // 4 mm.
  PointCloud plane;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) {
      const float u = 0.005f * i, v = 0.005f * j;
      plane.push_back({u, 0.6f * v, 0.8f * v}, {0, 0, 0});
    }
  EXPECT_NEAR(estimate_point_spacing(plane), 0.005, 0.001);
  PointCloud sphere;
  const int n = 70000;  // area 4 pi 0.09 = 1.13 m^2: spacing sqrt(1.13 / 70000) = 4.0 mm
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double y = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - y * y), a = golden * i;
    sphere.push_back((0.3 * Eigen::Vector3d(r * std::cos(a), y, r * std::sin(a))).cast<float>(),
                     {0, 0, 0});
  }
  EXPECT_NEAR(estimate_point_spacing(sphere), 0.0040, 0.0008);
  EXPECT_EQ(estimate_point_spacing(PointCloud()), 0);
}

TEST(SplatRenderer, BadSettingsAreErrors) {
  PointCloud cloud;
  Image im;
  RenderSettings s = small(0.01);
  s.width = 0;
  EXPECT_THROW(render_cloud(cloud, front(), s, im), ti::core::Error);
  s = small(-1);
  EXPECT_THROW(render_cloud(cloud, front(), s, im), ti::core::Error);
  s = small(0.01);
  s.splat_scale = 0;
  EXPECT_THROW(render_cloud(cloud, front(), s, im), ti::core::Error);
  s = small(0.01);
  s.max_splat_px = 0;
  EXPECT_THROW(render_cloud(cloud, front(), s, im), ti::core::Error);
}

TEST(SkeletonOverlay, DrawsBonesAndJointsOverTheImage) {
  Image im;
  render_cloud(PointCloud(), front(), small(0.01), im);
  // A horizontal bone through the target, from x = -0.4 to 0.4 m: pixels 40 to 60 on row 50.
  const Segment bone{{-0.4, 1, 0}, {0.4, 1, 0}};
  draw_skeleton({&bone, 1}, front(), {0, 255, 0}, 1, im);
  for (int x = 41; x <= 59; ++x)
    EXPECT_EQ(pixel(im, x, 49), (Rgb8{0, 255, 0})) << x;
  EXPECT_EQ(pixel(im, 50, 45), (Rgb8{1, 2, 3}));
  // A joint dot is twice the line width.
  EXPECT_EQ(pixel(im, 40, 50), (Rgb8{0, 255, 0}));
  // Overlay pixels count as covered (RGBA gives them alpha).
  EXPECT_FALSE(im.covered(45 * 100 + 50));
  EXPECT_TRUE(im.covered(49 * 100 + 50));
  // A bone from the target to just in front of the eye, off to the side: clipped to the image,
  // the part in view is drawn (it projects far outside the image at its near end).
  Image near_eye;
  render_cloud(PointCloud(), front(), small(0.01), near_eye);
  const Segment reaching{{0, 1, 0}, {0.3, 1, 1.98}};
  draw_skeleton({&reaching, 1}, front(), {0, 255, 0}, 1, near_eye);
  EXPECT_GT(near_eye.covered_pixels(), 40u);
  EXPECT_EQ(pixel(near_eye, 49, 49), (Rgb8{0, 255, 0}));  // the joint at the target
  // Wholly behind the eye: nothing.
  Image im2;
  render_cloud(PointCloud(), front(), small(0.01), im2);
  const Segment behind{{-0.4, 1, 3}, {0.4, 1, 4}};
  draw_skeleton({&behind, 1}, front(), {0, 255, 0}, 1, im2);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x)
      ASSERT_EQ(pixel(im2, x, y), (Rgb8{1, 2, 3}));
}

}  // namespace
