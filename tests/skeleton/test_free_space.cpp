// FreeSpace (lib/skeleton/free_space.h): where a view saw through, checked against a camera
// looking at a wall of points, cases worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "skeleton/free_space.h"

namespace {

using ti::skeleton::FreeSpace;
using ti::skeleton::FreeSpaceOptions;

// A 320x240 camera at the origin looking along world +z (camera and world axes equal), fx = fy =
// 300: at 2 m a pixel is 6.7 mm, a coarse pixel of 4 pixels 2.7 cm.
ti::core::Camera camera_at_origin() {
  ti::core::Camera c;
  c.width = 320;
  c.height = 240;
  c.intrinsics = {300, 300, 159.5, 119.5};
  return c;
}

// A wall of points 2 m in front of the camera, 0.4 x 0.4 m, centred on the optical axis, every
// 5 mm.
std::vector<Eigen::Vector3f> wall() {
  std::vector<Eigen::Vector3f> w;
  for (float x = -0.2f; x <= 0.2f; x += 0.005f)
    for (float y = -0.2f; y <= 0.2f; y += 0.005f)
      w.emplace_back(x, y, 2.0f);
  return w;
}

TEST(FreeSpace, InFrontOfTheWallIsFreeOnAndBehindItIsNot) {
  FreeSpace f({camera_at_origin()});
  f.build(wall());
  for (const bool cached : {false, true}) {
    auto is_free = [&](Eigen::Vector3f p) { return cached ? f.free(p) : f.free_exact(p); };
    EXPECT_TRUE(is_free({0, 0, 1.5f}));          // the camera saw the wall through it
    EXPECT_TRUE(is_free({0.05f, -0.1f, 1.9f}));  // 10 cm in front, beyond the 5 cm margin
    EXPECT_FALSE(is_free({0, 0, 1.97f}));        // within the margin
    EXPECT_FALSE(is_free({0, 0, 2.0f}));         // on it
    EXPECT_FALSE(is_free({0.1f, 0.1f, 2.5f}));   // behind it: hidden, nothing known
  }
}

TEST(FreeSpace, BesideTheWallIsFreeAtAnyDepth) {
  // Outside what the view saw of the points (its silhouette), at any depth: the ray went past.
  FreeSpace f({camera_at_origin()});
  f.build(wall());
  EXPECT_TRUE(f.free_exact({0.5f, 0, 2.0f}));
  EXPECT_TRUE(f.free_exact({0.6f, 0, 2.5f}));
  EXPECT_TRUE(f.free({0.5f, 0, 2.0f}));
  // Just beside the edge (within the dilation of one coarse pixel, 2.7 cm at 2 m) it is not.
  EXPECT_FALSE(f.free_exact({0.21f, 0, 2.0f}));
}

TEST(FreeSpace, OutsideTheImageOrBehindTheCameraSaysNothing) {
  FreeSpace f({camera_at_origin()});
  f.build(wall());
  EXPECT_FALSE(f.free_exact({3, 0, 2}));   // beyond the image's edge
  EXPECT_FALSE(f.free_exact({0, 0, -1}));  // behind the camera
  EXPECT_FALSE(f.free_exact({NAN, 0, 1}));
  EXPECT_FALSE(f.free({NAN, 0, 1}));
}

TEST(FreeSpace, AnyViewThatSawThroughDecides) {
  // A second camera on the x axis at 2 m looking along -x (towards the wall's side): it sees the
  // wall edge-on. A point beside the wall in depth (in front of it for the first camera, within
  // the margin) but where the second camera saw nothing is free.
  ti::core::Camera side = camera_at_origin();
  side.extrinsics.translation_m = {2, 0, 2};
  // Camera z (forward) = world -x, camera x = world +z, camera y = world y (down in the image).
  side.extrinsics.rotation << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  ASSERT_TRUE(ti::core::is_rotation(side.extrinsics.rotation));
  FreeSpace one({camera_at_origin()});
  FreeSpace two({camera_at_origin(), side});
  one.build(wall());
  two.build(wall());
  const Eigen::Vector3f p(0, 0, 1.8f);  // 20 cm in front of the wall
  EXPECT_TRUE(one.free_exact(p));
  EXPECT_TRUE(two.free_exact(p));
  const Eigen::Vector3f q(0, 0,
                          1.97f);  // within the first view's margin, off the wall for the second
  EXPECT_FALSE(one.free_exact(q));
  EXPECT_TRUE(two.free_exact(q));
  EXPECT_EQ(two.views(), 2u);
}

TEST(FreeSpace, WithoutViewsOrBeforeABuildNothingIsFree) {
  FreeSpace none;
  EXPECT_FALSE(none.has_views());
  none.build(wall());
  EXPECT_FALSE(none.free({0, 0, 1}));
  FreeSpace unbuilt({camera_at_origin()});
  EXPECT_FALSE(unbuilt.free({0, 0, 1}));
  // No points at all: every place a view looks at is outside its (empty) silhouette.
  FreeSpace empty({camera_at_origin()});
  empty.build({});
  EXPECT_TRUE(empty.free_exact({0, 0, 1}));
}

TEST(FreeSpace, BadOptionsAndCamerasAreRefused) {
  FreeSpaceOptions o;
  o.pixel_step = 0;
  EXPECT_THROW(FreeSpace({camera_at_origin()}, o), ti::core::Error);
  o = {};
  o.margin_m = -1;
  EXPECT_THROW(FreeSpace({camera_at_origin()}, o), ti::core::Error);
  ti::core::Camera sizeless = camera_at_origin();
  sizeless.width = 0;
  EXPECT_THROW(FreeSpace({sizeless}), ti::core::Error);
}

}  // namespace
