#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <tuple>

#include "common/studio_views.h"
#include "core/error.h"
#include "fusion/frame_selection.h"
#include "fusion/fusion.h"
#include "fusion/voxel_merge.h"
#include "metrics/surface_distance.h"
#include "stereo/trinocular.h"

namespace {

using ti::core::PointCloud;
using ti::core::Rgb8;
using ti::fusion::CropBox;
using ti::fusion::Fuser;
using ti::fusion::FusionSettings;
using ti::fusion::FusionStats;

ti::core::Camera test_camera(bool distorted) {
  ti::core::Camera c;
  c.width = 64;
  c.height = 48;
  c.intrinsics = {60.0, 61.0, 31.7, 24.2};
  if (distorted)
    c.distortion = {-0.2, 0.05, 0.001, -0.002, 0.0};
  // Looking along -x from (2, 1, 0.5), tilted a little.
  Eigen::Matrix3d r;
  r << 0, 0, -1, 0, -1, 0, -1, 0, 0;
  c.extrinsics.rotation = r * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  c.extrinsics.translation_m = {2.0, 1.0, 0.5};
  return c;
}

TEST(BackProjection, MatchesCameraUnproject) {
  for (bool distorted : {false, true}) {
    const ti::core::Camera cam = test_camera(distorted);
    ti::fusion::BackProjection bp(cam);
    ti::core::RgbdFrame f(cam.width, cam.height);
    std::mt19937 rng(3);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u)
        if ((u + v) % 3 != 0) {
          f.depth_mm.at<std::uint16_t>(v, u) = std::uint16_t(800 + rng() % 3000);
          f.colour.at<cv::Vec3b>(v, u) = cv::Vec3b(u, v, 7);
        }
    PointCloud out;
    out.set_has_cluster(true);
    out.push_back({9, 9, 9}, {1, 2, 3}, 4);  // appended to, not replaced
    const auto counts = bp.append(f, 17, std::nullopt, out);
    EXPECT_EQ(counts.depth_pixels, std::size_t(f.valid_pixels()));
    EXPECT_EQ(counts.cropped, 0u);
    ASSERT_EQ(out.size(), 1 + counts.depth_pixels);
    EXPECT_EQ(out.cluster(0), 4);
    std::size_t k = 1;
    double worst = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const int z = f.depth_mm.at<std::uint16_t>(v, u);
        if (!z)
          continue;
        const Eigen::Vector3d want = cam.unproject({double(u), double(v)}, z * 1e-3);
        worst = std::max(worst, (out.position(k).cast<double>() - want).norm());
        EXPECT_EQ(out.colour(k), (Rgb8{std::uint8_t(u), std::uint8_t(v), 7}));
        EXPECT_EQ(out.cluster(k), 17);
        ++k;
      }
    EXPECT_LT(worst, 2e-6) << "distorted " << distorted;
  }
}

TEST(BackProjection, CropsAndChecksSize) {
  const ti::core::Camera cam = test_camera(false);
  ti::fusion::BackProjection bp(cam);
  ti::core::RgbdFrame f(cam.width, cam.height);
  // The centre pixel at 1 m lies near (1, 1, 0.5); at 3 m near (-1, 1, 0.5).
  const int cu = 32, cv0 = 24;
  f.depth_mm.at<std::uint16_t>(cv0, cu) = 1000;
  f.depth_mm.at<std::uint16_t>(cv0, cu + 1) = 3000;
  PointCloud out;
  const CropBox box{{0, 0, 0}, {1.5f, 2, 1}};
  const auto counts = bp.append(f, 0, box, out);
  EXPECT_EQ(counts.depth_pixels, 2u);
  EXPECT_EQ(counts.cropped, 1u);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out.position(0).x(), 1.0, 0.01);
  EXPECT_FALSE(out.has_cluster());

  ti::core::RgbdFrame wrong(cam.width + 1, cam.height);
  EXPECT_THROW(bp.append(wrong, 0, std::nullopt, out), ti::core::Error);
  ti::core::Camera empty = cam;
  empty.width = 0;
  EXPECT_THROW(ti::fusion::BackProjection{empty}, ti::core::Error);
}

TEST(VoxelMerge, MeansColoursAndMajorityCluster) {
  PointCloud in(0, true);
  // Voxel [0, 0.01)^3: three points of cluster 2 after two of cluster 1.
  in.push_back({0.001f, 0.002f, 0.003f}, {10, 20, 30}, 1);
  in.push_back({0.003f, 0.002f, 0.003f}, {11, 20, 30}, 1);
  in.push_back({0.005f, 0.004f, 0.003f}, {10, 21, 30}, 2);
  in.push_back({0.007f, 0.004f, 0.003f}, {10, 20, 31}, 2);
  in.push_back({0.009f, 0.008f, 0.008f}, {10, 20, 30}, 2);
  // Voxel [-0.01, 0): floor, not truncation, decides; a tie goes to the earlier cluster.
  in.push_back({-0.001f, 0.001f, 0.001f}, {0, 0, 0}, 5);
  in.push_back({-0.009f, 0.001f, 0.001f}, {255, 255, 255}, 3);
  // Dropped: not finite.
  in.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0}, {1, 1, 1}, 9);
  in.push_back({std::numeric_limits<float>::infinity(), 0, 0}, {1, 1, 1}, 9);
  ti::fusion::VoxelMerger merger;
  PointCloud out;
  merger.merge(in, 0.01, out);
  ASSERT_EQ(out.size(), 2u);
  ASSERT_TRUE(out.has_cluster());
  // Ordered by voxel: x = -1 before x = 0 (same y and z).
  EXPECT_NEAR(out.position(0).x(), -0.005, 1e-7);
  EXPECT_NEAR(out.position(0).y(), 0.001, 1e-7);
  EXPECT_EQ(out.colour(0), (Rgb8{128, 128, 128}));  // (0 + 255) / 2 rounded
  EXPECT_EQ(out.cluster(0), 5);
  EXPECT_NEAR(out.position(1).x(), 0.005, 1e-7);
  EXPECT_NEAR(out.position(1).y(), 0.004, 1e-7);
  EXPECT_NEAR(out.position(1).z(), 0.004, 1e-7);
  EXPECT_EQ(out.colour(1), (Rgb8{10, 20, 30}));  // 10.2, 20.2, 30.2
  EXPECT_EQ(out.cluster(1), 2);
}

TEST(VoxelMerge, SeparateVoxelsStayAndOrderIsByVoxel) {
  PointCloud in;
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> cell(-50, 50);
  std::set<std::tuple<int, int, int>> cells;
  for (int i = 0; i < 2000; ++i) {
    const int x = cell(rng), y = cell(rng), z = cell(rng);
    if (!cells.insert({y, z, x}).second)
      continue;
    in.push_back({(x + 0.5f) * 0.004f, (y + 0.5f) * 0.004f, (z + 0.5f) * 0.004f}, {1, 2, 3});
  }
  ti::fusion::VoxelMerger merger;
  PointCloud out;
  merger.merge(in, 0.004, out);
  ASSERT_EQ(out.size(), cells.size());
  EXPECT_FALSE(out.has_cluster());
  std::size_t i = 0;
  for (const auto& [y, z, x] : cells) {  // std::set orders by (y, z, x), as the merge does
    EXPECT_NEAR(out.position(i).x(), (x + 0.5f) * 0.004f, 1e-6);
    EXPECT_NEAR(out.position(i).y(), (y + 0.5f) * 0.004f, 1e-6);
    ++i;
  }
}

TEST(VoxelMerge, RefusesBadSizesAndHugeSpans) {
  ti::fusion::VoxelMerger merger;
  PointCloud in, out;
  in.push_back({0, 0, 0}, {});
  EXPECT_THROW(merger.merge(in, 0.0, out), ti::core::Error);
  EXPECT_THROW(merger.merge(in, -1.0, out), ti::core::Error);
  EXPECT_THROW(merger.merge(in, std::nan(""), out), ti::core::Error);
  in.push_back({1000, 0, 0}, {});
  EXPECT_THROW(merger.merge(in, 1e-4, out), ti::core::Error);  // 10^7 voxels along x
  merger.merge(in, 0.01, out);
  EXPECT_EQ(out.size(), 2u);
  PointCloud empty;
  merger.merge(empty, 0.01, out);
  EXPECT_EQ(out.size(), 0u);
}

TEST(FrameSelection, EarliestAndThoseWithinTolerance) {
  using T = std::optional<std::uint64_t>;
  EXPECT_FALSE(ti::fusion::select_frame(std::vector<T>{}, 10));
  EXPECT_FALSE(ti::fusion::select_frame(std::vector<T>{T{}, T{}}, 10));
  const std::vector<T> heads{T{100}, T{}, T{95}, T{105}, T{106}};
  const auto s = ti::fusion::select_frame(heads, 10);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->time_ns, 95u);
  EXPECT_EQ(s->members, (std::vector<bool>{true, false, true, true, false}));
  const auto z = ti::fusion::select_frame(heads, 0);
  EXPECT_EQ(z->members, (std::vector<bool>{false, false, true, false, false}));
}

TEST(CaptureInstants, TheNearestInstantWithinTheToleranceOnceEach) {
  using T = std::optional<std::uint64_t>;
  using ti::fusion::FrameFate;
  constexpr std::uint64_t kMs = 1000000, kTol = 20 * kMs;
  ti::fusion::CaptureInstants c;
  c.set_rate(10, 1);  // instants 100 ms apart
  // The first instant: the median of the frames up to twice the tolerance after the earliest.
  std::vector<T> heads{T{100 * kMs}, T{85 * kMs}, T{115 * kMs}, T{160 * kMs}};
  auto s = c.select(heads, kTol);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->time_ns, 100 * kMs);
  EXPECT_EQ(s->members, (std::vector<bool>{true, true, true, false}));
  c.given(*s, heads, 4);
  EXPECT_EQ(c.next_ns(), T{200 * kMs});
  // A frame for the instant given is late; one between two instants belongs to none.
  EXPECT_EQ(c.fate(118 * kMs, kTol, false), FrameFate::kLate);
  EXPECT_EQ(c.fate(160 * kMs, kTol, false), FrameFate::kUnmatched);
  EXPECT_EQ(c.fate(181 * kMs, kTol, false), FrameFate::kKeep);
  // Frames on both sides of the instant, and one a period on.
  heads = {T{205 * kMs}, T{181 * kMs}, T{219 * kMs}, T{300 * kMs}};
  s = c.select(heads, kTol);
  EXPECT_EQ(s->time_ns, 200 * kMs);
  EXPECT_EQ(s->members, (std::vector<bool>{true, true, true, false}));
  // Most took part: the next instant moves to their median (5 ms late).
  c.given(*s, heads, 4);
  EXPECT_EQ(c.next_ns(), T{305 * kMs});
  // A gap (no frame for 305 or 405 ms): the grid's instant nearest to the earliest frame.
  heads = {T{498 * kMs}, T{510 * kMs}, T{}, T{}};
  s = c.select(heads, kTol);
  EXPECT_EQ(s->time_ns, 505 * kMs);
  EXPECT_EQ(s->members, (std::vector<bool>{true, true, false, false}));
  // Two of four: the instants keep their place.
  c.given(*s, heads, 4);
  EXPECT_EQ(c.next_ns(), T{605 * kMs});
  // Off the grid after a gap (a restart): the instants start again at the earliest frame.
  heads = {T{1250 * kMs}, T{1262 * kMs}, T{}, T{}};
  s = c.select(heads, kTol);
  EXPECT_EQ(s->time_ns, 1250 * kMs);
  EXPECT_EQ(s->members, (std::vector<bool>{true, true, false, false}));
  // Skipped to (a live deadline passed for an earlier instant): those before it are late.
  c.skip_to(1250 * kMs);
  EXPECT_EQ(c.fate(1150 * kMs, kTol, false), FrameFate::kLate);
  EXPECT_EQ(c.next_ns(), T{1250 * kMs});
}

TEST(CaptureInstants, AGridInPhaseWithTheRateKeepsItsRounding) {
  using T = std::optional<std::uint64_t>;
  ti::fusion::CaptureInstants c;
  c.set_rate(15, 1);
  const std::uint64_t period_tol = 33333333;
  for (std::uint64_t n = 1; n < 100; ++n) {
    const std::uint64_t t = n * 1000000000 / 15;  // a source's n / rate, rounded down
    const std::vector<T> heads{T{t}, T{t}};
    const auto s = c.select(heads, period_tol);
    ASSERT_TRUE(s);
    ASSERT_EQ(s->time_ns, t) << n;
    c.given(*s, heads, 2);
  }
}

TEST(CropBoxText, RoundTripAndErrors) {
  EXPECT_FALSE(ti::fusion::parse_crop_box(""));
  EXPECT_FALSE(ti::fusion::parse_crop_box("  "));
  const auto b = ti::fusion::parse_crop_box("-1, 0,-1.5,1,2.5, 1e0");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->min_m, Eigen::Vector3f(-1, 0, -1.5f));
  EXPECT_EQ(b->max_m, Eigen::Vector3f(1, 2.5f, 1));
  EXPECT_EQ(ti::fusion::format_crop_box(b), "-1,0,-1.5,1,2.5,1");
  EXPECT_EQ(ti::fusion::parse_crop_box("+0.5,0,0,1,1,1")->min_m.x(), 0.5f);
  const CropBox odd{{0.1f, -0.3f, 1e-7f}, {0.7f, 3.3f, 12345.678f}};
  EXPECT_EQ(ti::fusion::parse_crop_box(ti::fusion::format_crop_box(odd)), odd);
  for (const char* bad : {"1,2,3", "1,2,3,4,5,6,7", "a,0,0,1,1,1", "0,0,0,1,1,1x", "1,0,0,0,1,1",
                          "0,0,0,1,nan,1", "0,0,0,1,inf,1", "0;0;0;1;1;1", "0,0,0,0,1,1",
                          "0,0,0,1e39,1,1", "0,0,0,2e6,1,1", "0,0,0,1,1,", ",0,0,1,1,1"})
    EXPECT_THROW(ti::fusion::parse_crop_box(bad), ti::core::Error) << bad;
}

TEST(CropBoxText, RigOrABox) {
  const ti::fusion::CropSetting rig = ti::fusion::parse_crop_setting("rig");
  EXPECT_TRUE(rig.from_rig);
  EXPECT_FALSE(rig.box);
  EXPECT_EQ(ti::fusion::format_crop_setting(rig), "rig");
  const ti::fusion::CropSetting none = ti::fusion::parse_crop_setting("");
  EXPECT_FALSE(none.from_rig);
  EXPECT_FALSE(none.box);
  EXPECT_EQ(ti::fusion::format_crop_setting(none), "");
  const ti::fusion::CropSetting box = ti::fusion::parse_crop_setting("0,0,0,1,2,3");
  EXPECT_FALSE(box.from_rig);
  EXPECT_EQ(box.box, (CropBox{{0, 0, 0}, {1, 2, 3}}));
  EXPECT_EQ(ti::fusion::format_crop_setting(box), "0,0,0,1,2,3");
  EXPECT_THROW(ti::fusion::parse_crop_setting("Rig"), ti::core::Error);
  EXPECT_THROW(ti::fusion::parse_crop_setting(" rig"), ti::core::Error);
  const ti::core::Workspace room{{-1.5, 0, -0.25}, {1.5, 2.5, 0.75}};
  EXPECT_EQ(ti::fusion::crop_box_of(room), (CropBox{{-1.5f, 0, -0.25f}, {1.5f, 2.5f, 0.75f}}));
}

TEST(FusionTotals, SumsTheFramesAndGivesMeans) {
  ti::fusion::FusionTotals totals;
  EXPECT_EQ(totals.mean(double(totals.points)), 0.0);
  FusionStats a;
  a.clusters = 2;
  a.depth_pixels = 100;
  a.cropped = 10;
  a.merged = 80;
  a.outliers = 4;
  a.points = 76;
  a.back_projection_ms = 1.0;
  a.merge_ms = 2.0;
  a.outlier_ms = 0.5;
  FusionStats b = a;
  b.clusters = 3;
  b.points = 30;
  b.outlier_ms = 0.25;
  totals += a;
  totals += b;
  EXPECT_EQ(totals.frames, 2u);
  EXPECT_EQ(totals.clusters, 5u);
  EXPECT_EQ(totals.depth_pixels, 200u);
  EXPECT_EQ(totals.cropped, 20u);
  EXPECT_EQ(totals.outliers, 8u);
  EXPECT_EQ(totals.points, 106u);
  EXPECT_EQ(totals.last_points, 30u);
  EXPECT_EQ(totals.cpu_ms, 6.75);
  EXPECT_EQ(totals.mean(double(totals.points)), 53.0);
  EXPECT_EQ(totals.mean(totals.cpu_ms), 3.375);
}

TEST(FusionSettingsCheck, RefusesUnusableSettings) {
  FusionSettings s;
  s.voxel_m = -0.001;
  EXPECT_THROW(Fuser{s}, ti::core::Error);
  s = {};
  s.crop = CropBox{{0, 0, 0}, {1, 0, 1}};
  EXPECT_THROW(Fuser{s}, ti::core::Error);
  s = {};
  s.outliers.neighbours = 0;
  EXPECT_THROW(Fuser{s}, ti::core::Error);
  Fuser ok;
  s = {};
  s.outliers.stddev_mult = 0;
  EXPECT_THROW(ok.set_settings(s), ti::core::Error);
  EXPECT_EQ(ok.settings(), FusionSettings{});
}

TEST(Outliers, RemovesAStrayPointAndKeepsAPlane) {
  PointCloud cloud(0, true);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      cloud.push_back({i * 0.005f, j * 0.005f, 1.0f}, {1, 1, 1}, 3);
  cloud.push_back({0.1f, 0.1f, 1.3f}, {200, 0, 0}, 7);  // 30 cm off the plane
  const auto kept = ti::fusion::statistical_inliers(cloud, {8, 2.0});
  EXPECT_EQ(kept.size(), 1600u);
  EXPECT_EQ(kept.back(), 1599u);
  ti::fusion::keep_points(cloud, kept);
  EXPECT_EQ(cloud.size(), 1600u);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    ASSERT_EQ(cloud.cluster(i), 3);
  EXPECT_THROW(ti::fusion::statistical_inliers(cloud, {0, 2.0}), ti::core::Error);
  PointCloud few;
  few.push_back({0, 0, 0}, {});
  EXPECT_EQ(ti::fusion::statistical_inliers(few, {8, 2.0}).size(), 1u);
}

// The grid search finds exactly PCL's neighbours: the same points are kept, on a clean surface
// with strays near and far, duplicates, and a clump.
TEST(Outliers, AgreesWithPcl) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  std::uniform_real_distribution<float> anywhere(-1.0f, 1.0f);
  PointCloud cloud;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 90; ++j) {
      const float a = i * 0.05f, y = j * 0.006f;
      cloud.push_back({0.3f * std::cos(a), y + noise(rng), 0.3f * std::sin(a) + noise(rng)}, {});
    }
  for (int i = 0; i < 60; ++i)  // strays, some far from everything
    cloud.push_back({anywhere(rng), anywhere(rng) + 1.0f, anywhere(rng)}, {});
  for (int i = 0; i < 5; ++i)  // duplicates
    cloud.push_back(cloud.position(100), {});
  for (int i = 0; i < 12; ++i)  // a clump in mid-air
    cloud.push_back(Eigen::Vector3f(0.8f, 0.8f, 0.8f) + Eigen::Vector3f::Constant(0.001f * i), {});
  for (const ti::fusion::OutlierOptions o :
       {ti::fusion::OutlierOptions{8, 2.0}, ti::fusion::OutlierOptions{1, 1.0},
        ti::fusion::OutlierOptions{20, 0.5}}) {
    const auto ours = ti::fusion::statistical_inliers(cloud, o);
    const auto pcl = ti::fusion::statistical_inliers_pcl(cloud, o);
    EXPECT_LT(ours.size(), cloud.size());
    EXPECT_EQ(ours, pcl) << "k " << o.neighbours << " threshold " << o.stddev_mult;
  }
}

TEST(SurfaceDistance, PointTriangleByHand) {
  using V = Eigen::Vector3d;
  const V a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  using ti::metrics::point_triangle_distance;
  EXPECT_DOUBLE_EQ(point_triangle_distance({0.2, 0.2, 0.5}, a, b, c), 0.5);         // face
  EXPECT_DOUBLE_EQ(point_triangle_distance({-1, -1, 0}, a, b, c), std::sqrt(2.0));  // vertex a
  EXPECT_DOUBLE_EQ(point_triangle_distance({2, 0, 0}, a, b, c), 1.0);               // vertex b
  EXPECT_DOUBLE_EQ(point_triangle_distance({0.5, -2, 0}, a, b, c), 2.0);            // edge ab
  EXPECT_NEAR(point_triangle_distance({1, 1, 0}, a, b, c), std::sqrt(0.5), 1e-15);  // edge bc
  EXPECT_DOUBLE_EQ(point_triangle_distance({-3, 0.5, 4}, a, b, c), 5.0);            // edge ca
  // Degenerate: collinear vertices are a segment.
  EXPECT_DOUBLE_EQ(point_triangle_distance({0.5, 1, 0}, a, b, V(2, 0, 0)), 1.0);
}

TEST(SurfaceDistance, GridAgreesWithBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<int, 3>> triangles;
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3f c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k)
      vertices.push_back(c + Eigen::Vector3f(u(rng), u(rng), u(rng)) * 0.05f);
    triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  const ti::metrics::SurfaceDistance grid(vertices, triangles, 0.02);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3f p(u(rng) * 1.2f, u(rng) * 1.2f, u(rng) * 1.2f);
    double brute = 1e9;
    for (const auto& t : triangles)
      brute = std::min(brute, ti::metrics::point_triangle_distance(
                                  p.cast<double>(), vertices[t[0]].cast<double>(),
                                  vertices[t[1]].cast<double>(), vertices[t[2]].cast<double>()));
    ASSERT_NEAR(grid.distance(p, 0.2), std::min(brute, 0.2), 1e-12) << q;
  }
  EXPECT_THROW(ti::metrics::SurfaceDistance(vertices, std::vector<std::array<int, 3>>{{0, 1, 900}}),
               ti::core::Error);
  const auto s = ti::metrics::summarise_distances({0.004, 0.001, 0.02, 0.002, 0.003});
  EXPECT_EQ(s.count, 5u);
  EXPECT_DOUBLE_EQ(s.median_m, 0.003);
  EXPECT_DOUBLE_EQ(s.max_m, 0.02);
  EXPECT_EQ(s.above_1cm, 1u);
}

// The fusion target: from the studio's true depth, every fused point lies within 1 cm of the
// true surface, and one performer at 320x240 gives about 75,000 points.
TEST(FusionStudio, GroundTruthPointsLieOnTheSurface) {
  ti::test::StudioViews studio;
  FusionSettings s;
  s.voxel_m = 0.004;
  s.crop = CropBox{{-1, 0, -1}, {1, 2.5f, 1}};
  Fuser fuser(s);
  for (double t : {2.0, 9.0, 17.5}) {
    const auto f = studio.truth(t, 1);
    const auto surface = studio.surface(f.posed);
    PointCloud cloud;
    FusionStats st;
    fuser.fuse(studio.views(f.truth), cloud, &st);
    std::vector<double> d;
    std::array<int, 12> per_cluster{};
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      d.push_back(surface.distance(cloud.position(i)));
      per_cluster[cloud.cluster(i)]++;
    }
    const auto sum = ti::metrics::summarise_distances(d);
    std::printf(
        "t %.1f s: %zu depth pixels, %zu cropped, %zu points; distance median %.2f mm, "
        "95th %.2f mm, max %.2f mm; %.2f + %.2f ms\n",
        t, st.depth_pixels, st.cropped, st.points, sum.median_m * 1e3, sum.p95_m * 1e3,
        sum.max_m * 1e3, st.back_projection_ms, st.merge_ms);
    EXPECT_EQ(sum.above_1cm, 0u);
    EXPECT_LT(sum.max_m, 0.002);
    EXPECT_GT(st.points, 65000u);
    EXPECT_LT(st.points, 90000u);
    EXPECT_EQ(st.clusters, 12u);
    for (int c = 0; c < 12; ++c)
      EXPECT_GT(per_cluster[c], 1000) << "cluster " << c;
  }
}

// Without a merge every pixel with depth inside the box is a point.
TEST(FusionStudio, NoMergeKeepsEveryPixel) {
  ti::test::StudioViews studio;
  FusionSettings s;
  s.voxel_m = 0;
  s.crop = CropBox{{-1, 0.5f, -1}, {1, 2.5f, 1}};  // cuts the legs
  Fuser fuser(s);
  const auto f = studio.truth(4.0, 1);
  std::size_t pixels = 0;
  for (const auto& t : f.truth)
    pixels += std::size_t(t.valid_pixels());
  PointCloud cloud;
  FusionStats st;
  fuser.fuse(studio.views(f.truth), cloud, &st);
  EXPECT_EQ(st.depth_pixels, pixels);
  EXPECT_GT(st.cropped, pixels / 20);
  EXPECT_EQ(cloud.size(), pixels - st.cropped);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    ASSERT_GE(cloud.position(i).y(), 0.5f);
}

}  // namespace

namespace {

// From measured depth (titrinocular on every cluster): the distance of the fused points to the
// true surface, without and with outlier removal.
TEST(FusionStudio, StereoPointsNearTheSurface) {
  ti::test::StudioViews studio;
  std::vector<ti::stereo::TrinocularDepth> depth;
  for (const auto& c : studio.rig.clusters)
    depth.emplace_back(c);
  std::uint64_t key = 1;
  const int learn = depth[0].options().background.learn_frames;
  ti::core::RgbdFrame scratch;
  for (int i = 0; i < learn; ++i, ++key)
    for (std::size_t c = 0; c < depth.size(); ++c) {
      const auto f = studio.studios[c]->render_empty(i / 15.0, key);
      depth[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                       scratch);
    }
  for (bool outliers : {false, true}) {
    FusionSettings s;
    s.crop = CropBox{{-1, 0, -1}, {1, 2.5f, 1}};
    s.remove_outliers = outliers;
    Fuser fuser(s);
    std::vector<double> d;
    std::size_t points = 0;
    for (double t : {3.0, 11.0}) {
      std::vector<ti::core::RgbdFrame> frames(depth.size());
      ti::studio::PosedBody posed;
      for (std::size_t c = 0; c < depth.size(); ++c) {
        auto f = studio.studios[c]->render(t, key, ti::studio::StudioOutput::kCluster);
        depth[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                         frames[c]);
        posed = std::move(f.posed);
      }
      ++key;
      const auto surface = studio.surface(posed);
      PointCloud cloud;
      FusionStats st;
      fuser.fuse(studio.views(frames), cloud, &st);
      points += cloud.size();
      if (outliers) {
        EXPECT_GT(st.outliers, 100u);
      } else if (t == 3.0) {
        // A real fused cloud: the grid search keeps exactly the points PCL's filter keeps.
        EXPECT_EQ(ti::fusion::statistical_inliers(cloud, {8, 2.0}),
                  ti::fusion::statistical_inliers_pcl(cloud, {8, 2.0}));
      }
      for (std::size_t i = 0; i < cloud.size(); ++i)
        d.push_back(surface.distance(cloud.position(i)));
    }
    const auto sum = ti::metrics::summarise_distances(d);
    std::printf(
        "stereo, outlier removal %s: %zu points per frame; distance median %.2f mm, "
        "mean %.2f mm, 95th %.2f mm, %.2f %% beyond 1 cm\n",
        outliers ? "on" : "off", points / 2, sum.median_m * 1e3, sum.mean_m * 1e3, sum.p95_m * 1e3,
        100.0 * double(sum.above_1cm) / double(sum.count));
    EXPECT_GT(points / 2, 50000u);
    EXPECT_LT(sum.median_m, 0.012);
    EXPECT_LT(sum.p95_m, 0.04);
  }
}

}  // namespace
