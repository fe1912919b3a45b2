#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/point_cloud.h"
#include "core/rgbd_frame.h"

using ti::core::PointCloud;
using ti::core::Rgb8;

TEST(PointCloud, PushBackKeepsArraysInStep) {
  PointCloud c;
  c.set_has_cluster(true);
  c.push_back({1, 2, 3}, {10, 20, 30}, 7);
  c.push_back({-1, 0.5f, 4}, {1, 2, 3}, 11);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.xyz().size(), 6u);
  EXPECT_EQ(c.rgb().size(), 6u);
  EXPECT_EQ(c.clusters().size(), 2u);
  EXPECT_EQ(c.position(1), Eigen::Vector3f(-1, 0.5f, 4));
  EXPECT_EQ(c.colour(0), (Rgb8{10, 20, 30}));
  EXPECT_EQ(c.cluster(1), 11);
  EXPECT_EQ(c.positions().col(1), Eigen::Vector3f(-1, 0.5f, 4));
}

TEST(PointCloud, ClusterArrayIsOptional) {
  PointCloud c(3);
  EXPECT_FALSE(c.has_cluster());
  EXPECT_TRUE(c.clusters().empty());
  EXPECT_EQ(c.cluster(2), 0);
  c.set_has_cluster(true);
  EXPECT_EQ(c.clusters().size(), 3u);
  c.resize(5);
  EXPECT_EQ(c.clusters().size(), 5u);
  c.set_has_cluster(false);
  EXPECT_TRUE(c.clusters().empty());
}

TEST(PointCloud, BoundsIgnoreNonFinitePoints) {
  PointCloud c;
  c.push_back({1, -2, 3}, {});
  c.push_back({NAN, 100, 100}, {});
  c.push_back({-1, 5, 0}, {});
  c.push_back({0, -INFINITY, 0}, {});
  c.push_back({0, 0, INFINITY}, {});
  const auto b = c.bounds();
  EXPECT_EQ(b.min_m, Eigen::Vector3f(-1, -2, 0));
  EXPECT_EQ(b.max_m, Eigen::Vector3f(1, 5, 3));
  EXPECT_EQ(PointCloud().bounds().max_m, Eigen::Vector3f::Zero());
  PointCloud none;
  none.push_back({NAN, 0, 0}, {});
  EXPECT_EQ(none.bounds().min_m, Eigen::Vector3f::Zero());
}

TEST(PointCloud, EqualityComparesEveryArray) {
  PointCloud a, b;
  a.push_back({1, 2, 3}, {4, 5, 6});
  b.push_back({1, 2, 3}, {4, 5, 6});
  EXPECT_EQ(a, b);
  b.set_colour(0, {4, 5, 7});
  EXPECT_NE(a, b);
}

TEST(RgbdFrame, ZeroDepthMeansNoData) {
  ti::core::RgbdFrame f(8, 4);
  EXPECT_EQ(f.width(), 8);
  EXPECT_EQ(f.height(), 4);
  EXPECT_EQ(f.valid_pixels(), 0);
  f.depth_mm.at<std::uint16_t>(1, 2) = 1500;
  EXPECT_EQ(f.valid_pixels(), 1);
  EXPECT_NO_THROW(f.validate());
  f.colour = cv::Mat(4, 7, CV_8UC3);
  EXPECT_THROW(f.validate(), ti::core::Error);
}
