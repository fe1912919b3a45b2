// lib/metrics: image and rendered PSNR, D1 and colour PSNR, nearest-neighbour distances, against
// cases worked out by hand.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "core/error.h"
#include "metrics/cloud_quality.h"
#include "metrics/fidelity.h"
#include "metrics/frame_quality.h"
#include "metrics/rendered_quality.h"

namespace {

using ti::core::PointCloud;
using ti::core::Rgb8;
using namespace ti::metrics;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ImageError, ByHand) {
  // Two 2 x 1 images: pixel 0 background in both; pixel 1 covered in a only, colour (10, 20, 30)
  // against b's (13, 16, 30): squared error 9 + 16 + 0 = 25.
  ti::render::Image a, b;
  a.width = b.width = 2;
  a.height = b.height = 1;
  a.rgb = {0, 0, 0, 10, 20, 30};
  b.rgb = {0, 0, 0, 13, 16, 30};
  const float inf = std::numeric_limits<float>::infinity();
  a.depth_m = {inf, 1.0f};
  b.depth_m = {inf, inf};
  const ImageError e = image_error(a, b);
  EXPECT_DOUBLE_EQ(e.sse, 25);
  EXPECT_EQ(e.samples, 6u);
  EXPECT_DOUBLE_EQ(e.mse(), 25.0 / 6);
  EXPECT_EQ(e.foreground_samples, 3u);
  EXPECT_DOUBLE_EQ(e.foreground_mse(), 25.0 / 3);
  EXPECT_NEAR(psnr_db(e.mse(), 255), 10 * std::log10(255.0 * 255 * 6 / 25), 1e-12);
  EXPECT_EQ(psnr_db(0, 255), kInf);
  b.width = 1;
  EXPECT_THROW(image_error(a, b), ti::core::Error);
}

TEST(CloudQuality, ByHand) {
  // Reference (0,0,0) grey 100 and (1,0,0) black; test moves the first 0.1 m along z and makes
  // it 10 redder. Both directions: squared distances 0.01 and 0, MSE 0.005. Peak = the largest
  // box edge, 1 m: D1 PSNR = 10 log10(3 * 1 / 0.005) = 10 log10(600).
  PointCloud ref, test;
  ref.push_back({0, 0, 0}, {100, 100, 100});
  ref.push_back({1, 0, 0}, {0, 0, 0});
  test.push_back({0, 0, 0.1f}, {110, 100, 100});
  test.push_back({1, 0, 0}, {0, 0, 0});
  const CloudQuality q = cloud_quality(ref, test);
  EXPECT_DOUBLE_EQ(q.peak_m, 1);
  EXPECT_NEAR(q.test_to_reference.geometry_mse_m2, 0.005, 1e-8);
  EXPECT_NEAR(q.reference_to_test.geometry_mse_m2, 0.005, 1e-8);
  EXPECT_NEAR(q.d1_psnr_db, 10 * std::log10(600.0), 1e-5);
  EXPECT_NEAR(q.test_to_reference.mean_distance_m, 0.05, 1e-7);
  EXPECT_NEAR(q.test_to_reference.max_distance_m, 0.1, 1e-7);
  EXPECT_NEAR(q.test_to_reference.p95_distance_m, 0.1, 1e-7);
  // Colour: luma differs by 0.2126 * 10 in one of two points; R by 10, so RGB MSE = 100 / 3 / 2.
  const double luma_mse = (2.126 * 2.126) / 2;
  EXPECT_NEAR(q.test_to_reference.luma_mse, luma_mse, 1e-9);
  EXPECT_NEAR(q.luma_psnr_db, 10 * std::log10(255.0 * 255 / luma_mse), 1e-9);
  EXPECT_NEAR(q.rgb_psnr_db, 10 * std::log10(255.0 * 255 / (100.0 / 6)), 1e-9);
  // A given peak.
  EXPECT_NEAR(cloud_quality(ref, test, 2).d1_psnr_db, 10 * std::log10(3 * 4 / 0.005), 1e-5);
}

TEST(CloudQuality, TheSymmetricErrorIsTheWorseDirection) {
  // The test lacks the point at (2, 0, 0): test -> reference is exact, reference -> test has
  // squared distance 4 for one of two points.
  PointCloud ref, test;
  ref.push_back({0, 0, 0}, {0, 0, 0});
  ref.push_back({2, 0, 0}, {0, 0, 0});
  test.push_back({0, 0, 0}, {0, 0, 0});
  const CloudQuality q = cloud_quality(ref, test);
  EXPECT_EQ(q.test_to_reference.geometry_mse_m2, 0);
  EXPECT_NEAR(q.reference_to_test.geometry_mse_m2, 2, 1e-9);
  EXPECT_NEAR(q.d1_psnr_db, 10 * std::log10(3 * 4 / 2.0), 1e-6);  // peak 2 m
}

TEST(CloudQuality, IdenticalCloudsAreInfiniteAndBadInputIsAnError) {
  PointCloud c;
  for (int i = 0; i < 100; ++i)
    c.push_back({0.01f * i, 0.02f * (i % 7), 0}, {std::uint8_t(i), 3, 4});
  PointCloud with_nan = c;
  with_nan.push_back({std::nanf(""), 0, 0}, {255, 255, 255});
  const CloudQuality q = cloud_quality(c, with_nan);
  EXPECT_EQ(q.d1_psnr_db, kInf);
  EXPECT_EQ(q.luma_psnr_db, kInf);
  EXPECT_EQ(q.test_to_reference.points, 100u);
  EXPECT_THROW(cloud_quality(c, PointCloud()), ti::core::Error);
  EXPECT_THROW(cloud_quality(PointCloud(), c), ti::core::Error);
  EXPECT_THROW(cloud_quality(c, c, -1), ti::core::Error);
}

TEST(NearestNeighbours, AgreesWithBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<Eigen::Vector3f> pts(2000);
  for (auto& p : pts)
    p = {u(rng), u(rng), u(rng)};
  const NearestNeighbours nn(pts);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3f q(u(rng), u(rng), u(rng));
    float best = std::numeric_limits<float>::max();
    for (const auto& p : pts)
      best = std::min(best, (p - q).squaredNorm());
    float d2 = 0;
    const int i = nn.nearest(q, &d2);
    ASSERT_GE(i, 0);
    EXPECT_FLOAT_EQ(d2, best);
    EXPECT_FLOAT_EQ((pts[std::size_t(i)] - q).squaredNorm(), best);
  }
  EXPECT_EQ(NearestNeighbours({}).nearest({0, 0, 0}), -1);
}

// A textured cylinder (radius 0.25 m, 1.6 m tall, stripes of colour around it) standing at the
// origin, sampled every few millimetres.
PointCloud striped_cylinder(const Eigen::Vector3f& offset) {
  PointCloud c;
  for (int i = 0; i < 400; ++i)
    for (int j = 0; j < 320; ++j) {
      const double a = 2 * std::numbers::pi * i / 400, y = 0.1 + 0.005 * j;
      const bool stripe = (i / 20 + j / 20) % 2;
      c.push_back(
          Eigen::Vector3f(float(0.25 * std::cos(a)), float(y), float(0.25 * std::sin(a))) + offset,
          stripe ? Rgb8{230, 60, 40} : Rgb8{30, 90, 200});
    }
  return c;
}

TEST(RenderedQuality, ACloudAgainstItselfIsInfiniteAndShiftsLowerIt) {
  ti::render::RenderSettings s;
  s.width = 160;
  s.height = 120;
  const PointCloud ref = striped_cylinder({0, 0, 0});
  const RenderedQuality same = rendered_quality(ref, ref, s);
  EXPECT_EQ(same.psnr_db, kInf);
  EXPECT_EQ(same.foreground_psnr_db, kInf);
  EXPECT_GT(same.foreground_pixels, 6u * 1000);
  double last = kInf, last_fg = kInf;
  for (const float shift : {0.005f, 0.02f, 0.08f}) {
    const RenderedQuality q = rendered_quality(ref, striped_cylinder({shift, 0, 0}), s);
    EXPECT_LT(q.psnr_db, last) << shift;
    EXPECT_LT(q.foreground_psnr_db, last_fg) << shift;
    // The foreground is a part of the image, so its error per pixel is larger.
    EXPECT_LT(q.foreground_psnr_db, q.psnr_db);
    for (int v = 0; v < 6; ++v)
      EXPECT_LT(q.view_psnr_db[v], kInf);
    last = q.psnr_db;
    last_fg = q.foreground_psnr_db;
  }
  EXPECT_LT(last, 25);  // 8 cm off: far from the reference
}

TEST(FrameQuality, AFrameAndASummary) {
  ti::render::RenderSettings small;
  small.width = 120;
  small.height = 90;
  CompareOptions o;
  o.render = small;
  const PointCloud ref = striped_cylinder({0, 0, 0});
  const FrameQuality same = compare_frame(ref, ref, o);
  ASSERT_TRUE(same.rendered && same.geometry);
  EXPECT_EQ(same.rendered->psnr_db, kInf);
  EXPECT_EQ(same.reference_points, ref.size());
  const FrameQuality moved = compare_frame(ref, striped_cylinder({0.01f, 0, 0}), o);
  ASSERT_TRUE(moved.geometry);
  // Every point moved 1 cm; its nearest neighbour in the reference is at most that far.
  EXPECT_LE(moved.geometry->test_to_reference.max_distance_m, 0.0101);
  // Nothing to match against an empty cloud: no geometry, but a rendering (of nothing).
  const FrameQuality empty = compare_frame(ref, PointCloud(), o);
  EXPECT_FALSE(empty.geometry);
  ASSERT_TRUE(empty.rendered);
  EXPECT_LT(empty.rendered->psnr_db, moved.rendered->psnr_db);
  o.rendered = false;
  EXPECT_FALSE(compare_frame(ref, ref, o).rendered);

  QualitySummary sum;
  sum.add(same);
  sum.add(moved);
  sum.add(empty);
  EXPECT_EQ(sum.frames, 3u);
  EXPECT_EQ(sum.psnr_db.frames, 3u);
  EXPECT_EQ(sum.psnr_db.infinite, 1u);
  EXPECT_NEAR(sum.psnr_db.mean, (moved.rendered->psnr_db + empty.rendered->psnr_db) / 2, 1e-9);
  EXPECT_EQ(sum.psnr_db.min, empty.rendered->psnr_db);
  EXPECT_EQ(sum.d1_psnr_db.frames, 2u);
  EXPECT_EQ(sum.d1_psnr_db.infinite, 1u);
  EXPECT_EQ(sum.d1_psnr_db.mean, moved.geometry->d1_psnr_db);
  EXPECT_NEAR(sum.test_points_mean, 2.0 * ref.size() / 3, 1e-9);
}

}  // namespace

namespace {

// A 24-sided prism around the vertical axis (radius 0.25 m, from 0.1 to 1.7 m), its side as a
// mesh, and points on its side: `per_face` x `rows` per face, pushed `out_m` outwards along the
// face's normal, coloured by face (alternately red and white stripes).
struct Prism {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<int, 3>> triangles;
  static constexpr int kSides = 24;
  Prism() {
    for (int k = 0; k < kSides; ++k) {
      const double a = 2 * std::numbers::pi * k / kSides;
      for (const float y : {0.1f, 1.7f})
        vertices.emplace_back(float(0.25 * std::cos(a)), y, float(0.25 * std::sin(a)));
    }
    for (int k = 0; k < kSides; ++k) {
      const int a = 2 * k, b = 2 * ((k + 1) % kSides);
      triangles.push_back({a, b, a + 1});
      triangles.push_back({b, b + 1, a + 1});
    }
  }
  PointCloud points(double out_m, int per_face = 20, int rows = 320) const {
    PointCloud c;
    for (int k = 0; k < kSides; ++k) {
      const Eigen::Vector3f p0 = vertices[std::size_t(2 * k)];
      const Eigen::Vector3f p1 = vertices[std::size_t(2 * ((k + 1) % kSides))];
      Eigen::Vector3f n = 0.5f * (p0 + p1);
      n.y() = 0;
      n.normalize();
      const Rgb8 colour = k % 2 ? Rgb8{230, 230, 230} : Rgb8{200, 30, 30};
      for (int i = 0; i < per_face; ++i)
        for (int j = 0; j < rows; ++j) {
          Eigen::Vector3f p = p0 + (p1 - p0) * (float(i) + 0.5f) / float(per_face);
          p.y() = 0.1f + 1.6f * (float(j) + 0.5f) / float(rows);
          c.push_back(p + float(out_m) * n, colour);
        }
    }
    return c;
  }
};

ti::render::RenderSettings small_views() {
  ti::render::RenderSettings s;
  s.width = 160;
  s.height = 120;
  return s;
}

}  // namespace

TEST(Fidelity, TheTrueSurfaceItselfIsPerfect) {
  const Prism prism;
  const TrueSurface truth(prism.points(0), prism.vertices, prism.triangles);
  FidelityOptions o;
  o.render = small_views();
  const Fidelity f = measure_fidelity(truth, truth.cloud(), o);
  EXPECT_EQ(f.rendered.psnr_db, kInf);
  EXPECT_EQ(f.distance.count, 24u * 20 * 320 / 4);  // every 4th of 153,600 points
  EXPECT_LT(f.distance.max_m, 1e-5);
}

TEST(Fidelity, DistancesToTheSurfaceAndTheRenderedErrorGrowWithAnOffset) {
  const Prism prism;
  const TrueSurface truth(prism.points(0), prism.vertices, prism.triangles);
  FidelityOptions o;
  o.render = small_views();
  // Every point 1 cm outside the side: 1 cm from the surface (the prism is convex).
  const Fidelity near = measure_fidelity(truth, prism.points(0.01, 10, 160), o);
  EXPECT_NEAR(near.distance.mean_m, 0.01, 1e-5);
  EXPECT_NEAR(near.distance.p95_m, 0.01, 1e-5);
  EXPECT_EQ(near.distance.count, 24u * 10 * 160);
  const Fidelity far = measure_fidelity(truth, prism.points(0.05, 10, 160), o);
  EXPECT_NEAR(far.distance.mean_m, 0.05, 1e-5);
  EXPECT_LT(far.rendered.psnr_db, near.rendered.psnr_db);
  EXPECT_LT(near.rendered.psnr_db, kInf);
  // Beyond the cap a point counts as the cap.
  o.cap_m = 0.02;
  EXPECT_NEAR(measure_fidelity(truth, prism.points(0.05, 10, 160), o).distance.mean_m, 0.02, 1e-9);
  // At most max_points distances, from an even stride.
  o.max_points = 1000;
  const Fidelity few = measure_fidelity(truth, prism.points(0.01, 10, 160), o);
  EXPECT_LE(few.distance.count, 1000u);
  EXPECT_GE(few.distance.count, 900u);
  EXPECT_NEAR(few.distance.mean_m, 0.01, 1e-5);
}

TEST(Fidelity, BadInputIsAnError) {
  const Prism prism;
  EXPECT_THROW(TrueSurface(PointCloud(), prism.vertices, prism.triangles), ti::core::Error);
  std::vector<std::array<int, 3>> broken = prism.triangles;
  broken[3][1] = 999;
  EXPECT_THROW(TrueSurface(prism.points(0), prism.vertices, broken), ti::core::Error);
  const TrueSurface truth(prism.points(0, 4, 40), prism.vertices, prism.triangles);
  FidelityOptions o;
  o.render = small_views();
  o.cap_m = 0;
  EXPECT_THROW(measure_fidelity(truth, truth.cloud(), o), ti::core::Error);
  o.cap_m = 0.1;
  o.max_points = 0;
  EXPECT_THROW(measure_fidelity(truth, truth.cloud(), o), ti::core::Error);
}
