// tirender: clouds in, video out; formats, the camera, the tiled views, the overlays and bad
// input, through GstHarness.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "gst/cloud_buffer.h"
#include "gst/skeleton_meta.h"

namespace {

// A red square of points 0.4 m wide, 5 mm apart, facing +z at the default target's height.
ti::core::PointCloud red_square(float x0 = -0.2f) {
  ti::core::PointCloud c;
  for (int i = 0; i < 80; ++i)
    for (int j = 0; j < 80; ++j)
      c.push_back({x0 + 0.005f * i, 0.7f + 0.005f * j, 0}, {220, 10, 10});
  return c;
}

struct Frame {
  int width = 0, height = 0;
  std::string format;
  std::vector<std::uint8_t> bytes;
  int stride = 0;
};

// Pushes `cloud` through a tirender harness with `props` and output caps `caps`.
Frame render(const std::string& props, const std::string& caps, const ti::core::PointCloud& cloud,
             GstBuffer* with_meta = nullptr) {
  ti::test::Harness h("tirender " + props);
  h.set_src_caps("application/x-ti-cloud, framerate=(fraction)15/1");
  gst_harness_set_sink_caps_str(h.get(), caps.c_str());
  GstBuffer* in = with_meta ? with_meta : ti::gst::cloud_to_buffer(cloud);
  GST_BUFFER_PTS(in) = 0;
  EXPECT_EQ(h.push(in), GST_FLOW_OK);
  Frame f;
  GstBuffer* out = h.pull();
  EXPECT_NE(out, nullptr);
  if (!out)
    return f;
  GstCaps* c = h.output_caps();
  GstVideoInfo info;
  EXPECT_TRUE(gst_video_info_from_caps(&info, c));
  gst_caps_unref(c);
  f.width = GST_VIDEO_INFO_WIDTH(&info);
  f.height = GST_VIDEO_INFO_HEIGHT(&info);
  f.format = gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(&info));
  f.stride = GST_VIDEO_INFO_PLANE_STRIDE(&info, 0);
  f.bytes = ti::test::buffer_bytes(out);
  EXPECT_EQ(f.bytes.size(), GST_VIDEO_INFO_SIZE(&info));
  gst_buffer_unref(out);
  return f;
}

const std::uint8_t* at(const Frame& f, int x, int y) {
  const int bpp = f.format == "RGB" ? 3 : 4;
  return &f.bytes[std::size_t(y) * std::size_t(f.stride) + std::size_t(bpp * x)];
}

TEST(Render, DrawsTheCloudWhereTheCameraSeesIt) {
  // Eye 2 m in front of (0, 0.9, 0), 90 degrees on 200 x 200: f = 100 px, the square spans
  // x in [-0.2, 0.2] m -> pixels 90 to 110, y in [0.7, 1.1] m -> rows 90 to 110.
  const std::string props =
      "width=200 height=200 distance=2 elevation=0 fov=90 background=0x102030";
  const Frame f = render(props, "video/x-raw, format=RGB", red_square());
  ASSERT_EQ(f.width, 200);
  ASSERT_EQ(f.height, 200);
  EXPECT_EQ(f.format, "RGB");
  const std::uint8_t* centre = at(f, 100, 100);
  EXPECT_EQ(centre[0], 220);
  EXPECT_EQ(centre[1], 10);
  const std::uint8_t* corner = at(f, 5, 5);
  EXPECT_EQ(corner[0], 0x10);
  EXPECT_EQ(corner[1], 0x20);
  EXPECT_EQ(corner[2], 0x30);
  int red = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x)
      red += at(f, x, y)[0] == 220;
  EXPECT_GT(red, 19 * 19);
  EXPECT_LT(red, 23 * 23);
  // Seen from behind (azimuth 180) the square is mirrored but still there; from the side
  // (azimuth 90) it is edge-on: a thin line.
  EXPECT_EQ(
      at(render(props + " azimuth=180", "video/x-raw, format=RGB", red_square()), 100, 100)[0],
      220);
  // Looking at a target 0.5 m to the right moves the square left: pixels 65 to 85.
  const Frame moved = render(props + " target=0.5,0.9,0", "video/x-raw, format=RGB", red_square());
  EXPECT_EQ(at(moved, 75, 100)[0], 220);
  EXPECT_EQ(at(moved, 100, 100)[0], 0x10);
  int side = 0;
  const Frame s = render(props + " azimuth=90", "video/x-raw, format=RGB", red_square());
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x)
      side += at(s, x, y)[0] == 220;
  EXPECT_LT(side, 4 * 23);
}

TEST(Render, NegotiatesRgbaAndBgrx) {
  const std::string props = "width=64 height=48 distance=2 elevation=0 fov=90";
  const Frame rgba = render(props, "video/x-raw, format=RGBA", red_square());
  EXPECT_EQ(rgba.format, "RGBA");
  EXPECT_EQ(at(rgba, 32, 24)[0], 220);
  EXPECT_EQ(at(rgba, 32, 24)[3], 255);  // covered
  EXPECT_EQ(at(rgba, 1, 1)[3], 0);      // background
  const Frame bgrx = render(props, "video/x-raw, format=BGRx", red_square());
  EXPECT_EQ(bgrx.format, "BGRx");
  EXPECT_EQ(at(bgrx, 32, 24)[2], 220);
  EXPECT_EQ(at(bgrx, 32, 24)[0], 10);
}

TEST(Render, TiledShowsSixViews) {
  // A square off to the side, x in [0.3, 0.7]: seen from azimuths 0, 60, ..., 300 it sits
  // differently in each tile, and the tiles differ.
  const Frame f = render("tiled=true width=300 height=200 elevation=0", "video/x-raw, format=RGB",
                         red_square(0.3f));
  ASSERT_EQ(f.width, 300);
  int tiles_with_red = 0;
  for (int t = 0; t < 6; ++t) {
    int red = 0;
    for (int y = 0; y < 100; ++y)
      for (int x = 0; x < 100; ++x)
        red += at(f, (t % 3) * 100 + x, (t / 3) * 100 + y)[0] == 220;
    tiles_with_red += red > 0;
  }
  // Edge-on views (azimuth 90 and 270) show a line, the others a patch: all six show it.
  EXPECT_EQ(tiles_with_red, 6);
}

TEST(Render, DrawsTheFittedSkeleton) {
  auto skeleton = std::make_shared<ti::core::Skeleton>();
  ti::core::Link bone;
  bone.name = "bone";
  bone.joint_rest_m = {-0.3, 0.9, 0.2};
  bone.tip_rest_m = {0.3, 0.9, 0.2};
  skeleton->links.push_back(bone);
  GstBuffer* b = ti::gst::cloud_to_buffer(ti::core::PointCloud());
  ti::gst::SkeletonFit fit;
  fit.skeleton = skeleton;
  fit.link_transforms = {Eigen::Isometry3d::Identity()};
  fit.joint_positions_m = {bone.joint_rest_m};
  fit.state = "tracking";
  ti::gst::add_skeleton_meta(b, fit);
  const std::string props = "width=200 height=200 distance=2 elevation=0 fov=90";
  GstBuffer* b2 = gst_buffer_copy(b);
  const Frame with = render(props + " show-skeleton=true", "video/x-raw, format=RGB", {}, b);
  const Frame without = render(props, "video/x-raw, format=RGB", {}, b2);
  // The bone is drawn across the middle row, in green: 1.8 m from the eye, from x = -0.3 to 0.3 m,
  // pixels 100 -/+ 100 * 0.3 / 1.8, 33 pixels and the joint dots.
  int green = 0;
  for (int x = 0; x < 200; ++x)
    green += at(with, x, 99)[1] > 200;
  EXPECT_GE(green, 33);
  EXPECT_LE(green, 37);
  for (std::size_t i = 0; i < without.bytes.size(); ++i)
    ASSERT_EQ(without.bytes[i], 0) << i;
}

TEST(Render, AnEmptyCloudIsTheBackground) {
  const Frame f = render("width=16 height=8 background=0xff0000", "video/x-raw, format=RGB",
                         ti::core::PointCloud());
  ASSERT_EQ(f.width, 16);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x) {
      EXPECT_EQ(at(f, x, y)[0], 255);
      EXPECT_EQ(at(f, x, y)[1], 0);
    }
}

TEST(Render, ABadCloudBufferIsAnError) {
  ti::test::Harness h("tirender");
  h.set_src_caps("application/x-ti-cloud");
  GstBuffer* b = gst_buffer_new_allocate(nullptr, 7, nullptr);
  gst_buffer_memset(b, 0, 0xff, 7);
  EXPECT_EQ(h.push(b), GST_FLOW_ERROR);
}

TEST(Render, TiledNeedsRoomForSixViews) {
  const std::string err = ti::test::pipeline_error(
      "fakesrc num-buffers=0 ! application/x-ti-cloud ! tirender tiled=true width=2 height=2 ! "
      "fakesink");
  EXPECT_NE(err.find("six tiles need at least 3x2 pixels"), std::string::npos) << err;
}

TEST(Render, ABadTargetIsRefused) {
  const ti::test::ObjectPtr<GstElement> e(gst_element_factory_make("tirender", nullptr));
  ASSERT_TRUE(e);
  ti::test::ElementBus bus(e.get());
  g_object_set(e.get(), "target", "1,2", nullptr);
  gchar* target = nullptr;
  g_object_get(e.get(), "target", &target, nullptr);
  EXPECT_STREQ(target, "0,0.9,0");  // kept the default
  g_free(target);
  const std::vector<std::string> warnings = bus.warnings();
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("three comma-separated numbers"), std::string::npos) << warnings[0];
}

}  // namespace
