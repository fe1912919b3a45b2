// lib/stereo: rectification, background model, trinocular matching, and the accuracy targets on
// the synthetic studio and on Middlebury's Tsukuba.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "common/middlebury.h"
#include "core/error.h"
#include "io/rig_file.h"
#include "stereo/background.h"
#include "stereo/depth_accuracy.h"
#include "stereo/rectification.h"
#include "stereo/trinocular.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"

using namespace ti::stereo;
using ti::core::CameraRole;

namespace {

// Where a world point lands in rectified camera j, from the geometry alone.
Eigen::Vector2d rectified_pixel(const RectifiedGeometry& g, int j, const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = g.rotation.transpose() * (world - g.reference_m) - g.offset_m[j];
  return {g.f * p.x() / p.z() + g.cx, g.f * p.y() / p.z() + g.cy};
}

// Bilinear look-up of a CV_32FC2 map built from the fixed-point remap tables: the original pixel
// a rectified pixel samples.
Eigen::Vector2d map_lookup(const RectificationMaps& m, int j, int u, int v) {
  cv::Mat mx, my;
  cv::convertMaps(m.map1[j], m.map2[j], mx, my, CV_32FC1);
  return {mx.at<float>(v, u), my.at<float>(v, u)};
}

}  // namespace

TEST(Rectification, StudioTripletSharesOnePlaneAndShiftsAreLinearInInverseDepth) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  for (int id : {0, 1, 6}) {
    const ti::core::Cluster& cl = rig.clusters[id];
    const RectifiedGeometry g = make_rectified_geometry(cl);
    EXPECT_NEAR(g.offset_m[1].y(), 0, 1e-12);  // second: along the rectified x axis
    EXPECT_NEAR(g.offset_m[1].z(), 0, 1e-12);
    EXPECT_NEAR(g.offset_m[2].z(), 0, 1e-12);  // third: in the same plane
    EXPECT_NEAR(g.offset_m[1].x(), ti::studio::kHorizontalBaselineM, 0.01);
    EXPECT_NEAR(g.offset_m[2].y(), ti::studio::kVerticalBaselineM, 0.01);  // below: +y
    const RectificationMaps maps = make_rectification_maps(cl, g);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, 1.3, 0.2), Eigen::Vector3d(-0.1, 0.9, 0),
                                     Eigen::Vector3d(0.15, 1.6, -0.2)}) {
      const Eigen::Vector3d pr = g.rotation.transpose() * (p - g.reference_m);
      const Eigen::Vector2d r0 = rectified_pixel(g, 0, p);
      for (int j = 0; j < kTripletSize; ++j) {
        const Eigen::Vector2d rj = rectified_pixel(g, j, p);
        // The shift model.
        EXPECT_LT((rj - (r0 + g.shift_px(j, 1.0 / pr.z()))).norm(), 1e-9);
        // The remap table samples the original image where the camera sees the point.
        const int u = int(std::lround(rj.x())), v = int(std::lround(rj.y()));
        ASSERT_TRUE(u >= 0 && v >= 0 && u < g.width && v < g.height);
        const ti::core::Camera& cam = cl.camera(triplet_role(j));
        // The point seen by rectified pixel (u, v) at the same depth.
        const Eigen::Vector3d ray_rect((u - g.cx) / g.f, (v - g.cy) / g.f, 1);
        const Eigen::Vector3d q = g.reference_m + g.rotation * (g.offset_m[j] + ray_rect * pr.z());
        const Eigen::Vector2d expect = *cam.project(q);
        EXPECT_LT((map_lookup(maps, j, u, v) - expect).norm(), 0.05) << "cluster " << id;
      }
      // The reference map and depth factor invert the reference camera.
      const ti::core::Camera& ref = cl.camera(CameraRole::kReference);
      const Eigen::Vector2d px = *ref.project(p);
      const int x = int(std::lround(px.x())), y = int(std::lround(px.y()));
      const cv::Vec2f uv = maps.reference_to_rectified.at<cv::Vec2f>(y, x);
      const Eigen::Vector3d on_ray = ref.unproject(Eigen::Vector2d(x, y), 1.0);
      const Eigen::Vector3d on_ray_rect = g.rotation.transpose() * (on_ray - g.reference_m);
      EXPECT_NEAR(uv[0], g.f * on_ray_rect.x() / on_ray_rect.z() + g.cx, 1e-3);
      EXPECT_NEAR(uv[1], g.f * on_ray_rect.y() / on_ray_rect.z() + g.cy, 1e-3);
      EXPECT_NEAR(maps.depth_factor.at<float>(y, x), 1.0 / on_ray_rect.z(), 1e-5);
    }
    // The whole reference view fits the rectified image.
    for (int y = 0; y < maps.reference_to_rectified.rows; ++y)
      for (int x = 0; x < maps.reference_to_rectified.cols; ++x) {
        const cv::Vec2f uv = maps.reference_to_rectified.at<cv::Vec2f>(y, x);
        ASSERT_TRUE(uv[0] >= -0.01 && uv[1] >= -0.01 && uv[0] <= g.width - 0.99 &&
                    uv[1] <= g.height - 0.99);
      }
  }
}

TEST(Rectification, CollinearTripletIsHorizontal) {
  const ti::core::Cluster cl = ti::test::tsukuba_cluster(4, 2);
  const RectifiedGeometry g = make_rectified_geometry(cl);
  EXPECT_NEAR(g.offset_m[1].x(), 0.1, 1e-12);
  EXPECT_NEAR(g.offset_m[2].x(), -0.1, 1e-12);
  EXPECT_NEAR(g.offset_m[2].y(), 0, 1e-12);
  EXPECT_TRUE(g.rotation.isIdentity(1e-12));
  EXPECT_EQ(g.width, 384);
  EXPECT_EQ(g.height, 288);
}

TEST(Rectification, RefusesTripletsThatCannotBeRectified) {
  ti::core::Cluster cl = ti::test::tsukuba_cluster(4, 2);
  cl.camera(CameraRole::kThird).extrinsics.translation_m = Eigen::Vector3d::Zero();
  EXPECT_THROW(make_rectified_geometry(cl), ti::core::Error);
  cl = ti::test::tsukuba_cluster(4, 2);
  // Third camera straight ahead of the reference: the plane of centres is edge-on.
  cl.camera(CameraRole::kThird).extrinsics.translation_m = Eigen::Vector3d(0.1, 0, 0.3);
  try {
    make_rectified_geometry(cl);
    FAIL() << "expected an error";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("degrees"), std::string::npos) << e.what();
  }
}

TEST(Background, LearnsAPlateThenFindsWhatIsNew) {
  BackgroundModel model({.mode = BackgroundMode::kAdaptive, .learn_frames = 5});
  cv::RNG rng(3);
  cv::Mat plate(60, 80, CV_8U), fg;
  rng.fill(plate, cv::RNG::UNIFORM, 40, 200);
  for (int i = 0; i < 5; ++i) {
    cv::Mat noisy;
    plate.convertTo(noisy, CV_8U);
    cv::Mat n(plate.size(), CV_16S);
    rng.fill(n, cv::RNG::NORMAL, 0, 2);
    cv::add(plate, n, noisy, cv::noArray(), CV_8U);
    EXPECT_TRUE(model.learning());
    model.apply(noisy, cv::Mat(), fg);
    EXPECT_EQ(cv::countNonZero(fg), 0);
  }
  EXPECT_FALSE(model.learning());
  cv::Mat frame = plate.clone();
  cv::rectangle(frame, cv::Rect(20, 10, 30, 25), cv::Scalar(250), cv::FILLED);
  model.apply(frame, cv::Mat(), fg);
  const int inside = cv::countNonZero(fg(cv::Rect(20, 10, 30, 25)));
  EXPECT_GT(inside, 30 * 25 * 9 / 10);  // texture that happens to be near 250 may be missed
  EXPECT_EQ(cv::countNonZero(fg) - inside, 0);
  // Invalid pixels are never foreground.
  cv::Mat valid(plate.size(), CV_8U, cv::Scalar(255));
  valid(cv::Rect(0, 0, 35, 60)).setTo(0);
  model.apply(frame, valid, fg);
  EXPECT_EQ(cv::countNonZero(fg(cv::Rect(0, 0, 35, 60))), 0);
}

TEST(Background, AdaptiveFollowsSlowLightChangesAndPlateModeDoesNot) {
  for (BackgroundMode mode : {BackgroundMode::kAdaptive, BackgroundMode::kPlate}) {
    BackgroundModel model({.mode = mode, .learn_frames = 3, .learning_rate = 0.1});
    cv::Mat plate(40, 40, CV_8U, cv::Scalar(100)), fg;
    for (int i = 0; i < 3; ++i)
      model.apply(plate, cv::Mat(), fg);
    // The light rises by 0.5 grey levels a frame, to 40 levels above the plate.
    for (int i = 1; i <= 80; ++i)
      model.apply(plate + cv::Scalar(i / 2.0), cv::Mat(), fg);
    if (mode == BackgroundMode::kAdaptive)
      EXPECT_EQ(cv::countNonZero(fg), 0);
    else
      EXPECT_EQ(cv::countNonZero(fg), 40 * 40);
  }
}

TEST(Background, RestartLearnsANewPlateAndNoneSeesEverything) {
  BackgroundModel model({.mode = BackgroundMode::kPlate, .learn_frames = 2});
  cv::Mat a(30, 30, CV_8U, cv::Scalar(50)), b(30, 30, CV_8U, cv::Scalar(150)), fg;
  model.apply(a, cv::Mat(), fg);
  model.apply(a, cv::Mat(), fg);
  model.apply(b, cv::Mat(), fg);
  EXPECT_EQ(cv::countNonZero(fg), 900);
  model.restart();
  EXPECT_TRUE(model.learning());
  model.apply(b, cv::Mat(), fg);
  model.apply(b, cv::Mat(), fg);
  model.apply(b, cv::Mat(), fg);
  EXPECT_EQ(cv::countNonZero(fg), 0);
  model.set_options({.mode = BackgroundMode::kNone});
  model.apply(b, cv::Mat(), fg);
  EXPECT_EQ(cv::countNonZero(fg), 900);
}

TEST(Matcher, CensusBitsAreTheDarkerNeighbours) {
  // 3 x 3 window: neighbours in row-major order, the first one ends up in the highest bit.
  const cv::Mat g = (cv::Mat_<std::uint8_t>(3, 4) << 9, 1, 5, 0,  //
                     2, 5, 7, 0,                                  //
                     5, 6, 3, 0);
  cv::Mat out;
  census_transform(g, 3, 3, cv::Rect(0, 0, 4, 3), out);
  const auto word = [&](int y, int x) {
    return reinterpret_cast<const std::uint64_t*>(out.ptr<double>(y))[x];
  };
  // Centre (1, 1) = 5: neighbours 9 1 5 / 2 . 7 / 5 6 3 -> darker: 1, 2, 3 -> 0b01010001.
  EXPECT_EQ(word(1, 1), 0b01010001u);
  // Centre (1, 2) = 7: neighbours 1 5 0 / 5 . 0 / 6 3 0 -> all darker.
  EXPECT_EQ(word(1, 2), 0b11111111u);
  // The border and pixels outside the region get 0.
  EXPECT_EQ(word(0, 1), 0u);
  census_transform(g, 3, 3, cv::Rect(2, 0, 2, 3), out);
  EXPECT_EQ(word(1, 1), 0u);
  EXPECT_EQ(word(1, 2), 0b11111111u);
}

TEST(Matcher, RefusesUnworkableOptions) {
  const RectifiedGeometry g = make_rectified_geometry(ti::test::tsukuba_cluster(4, 2));
  EXPECT_THROW(TrinocularMatcher(g, {.min_depth_m = 2, .max_depth_m = 1}), ti::core::Error);
  EXPECT_THROW(TrinocularMatcher(g, {.min_depth_m = 0.01, .max_depth_m = 10}), ti::core::Error);
  EXPECT_THROW(TrinocularMatcher(g, {.p1 = 10, .p2 = 5}), ti::core::Error);
}

// A fronto-parallel textured plane: depth comes out right to a fraction of a pixel.
TEST(Trinocular, TexturedPlaneAtKnownDepth) {
  ti::core::Cluster cl = ti::test::tsukuba_cluster(4, 2);
  const double z = 6.0;  // disparity 10 px
  cv::Mat wide(288, 384 + 40, CV_8U);
  cv::RNG rng(11);
  rng.fill(wide, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(wide, wide, {0, 0}, 1.2);
  std::array<cv::Mat, 3> gray;
  const int disparity = int(std::lround(ti::test::kTsukubaFocalPx * 0.1 / z));
  gray[0] = wide.colRange(20, 20 + 384).clone();
  gray[1] = wide.colRange(20 + disparity, 20 + disparity + 384).clone();  // camera to the right
  gray[2] = wide.colRange(20 - disparity, 20 - disparity + 384).clone();
  cv::Mat colour;
  cv::cvtColor(gray[0], colour, cv::COLOR_GRAY2RGB);
  TrinocularDepth depth(cl, {.background = {.mode = BackgroundMode::kNone},
                             .matcher = {.min_depth_m = 3, .max_depth_m = 20}});
  ti::core::RgbdFrame out;
  const TrinocularStats stats = depth.process(gray, colour, out);
  EXPECT_FALSE(stats.learning);
  int good = 0, total = 0;
  for (int y = 20; y < 268; ++y)
    for (int x = 40; x < 344; ++x) {
      ++total;
      const int mm = out.depth_mm.at<std::uint16_t>(y, x);
      good += mm && std::abs(mm - z * 1000) < z * 1000 * 0.01;
    }
  EXPECT_GT(good, total * 98 / 100) << good << " of " << total;
  // Colour is the colour camera's where there is depth.
  EXPECT_EQ(out.colour.at<cv::Vec3b>(100, 100)[0], gray[0].at<std::uint8_t>(100, 100));
}

// The accuracy target on the synthetic studio: foreground pixels against the true depth.
TEST(Trinocular, StudioAccuracyTargets) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  DepthAccuracyPool pool;
  for (int id : {0, 1, 4, 7, 9}) {
    ti::studio::StudioSettings settings;
    settings.cluster = id;
    settings.seed = 5;
    ti::studio::Studio studio(settings, rig);
    TrinocularDepth depth(rig.clusters[id], TrinocularOptions{});
    DepthAccuracyPool cluster_pool;
    std::uint64_t key = 1;
    for (int i = 0; i < depth.options().background.learn_frames; ++i) {
      const ti::studio::StudioFrame f = studio.render_empty(i / 15.0, key++);
      ti::core::RgbdFrame out;
      const TrinocularStats s = depth.process(
          {f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, out);
      EXPECT_TRUE(s.learning);
      EXPECT_EQ(out.valid_pixels(), 0);
    }
    for (double t : {1.0, 4.0, 8.5, 13.0, 21.0}) {
      const ti::studio::StudioFrame f =
          studio.render(t, key++, ti::studio::StudioOutput::kCluster, true);
      ti::core::RgbdFrame out;
      const TrinocularStats s = depth.process(
          {f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, out);
      EXPECT_FALSE(s.learning);
      cluster_pool.add(out.depth_mm, f.images.true_depth_mm);
      pool.add(out.depth_mm, f.images.true_depth_mm);
    }
    std::printf("cluster %d (%d hypotheses): %s\n", id, depth.hypotheses(),
                cluster_pool.result().summary().c_str());
  }
  const DepthAccuracy a = pool.result();
  std::printf("all: %s\n", a.summary().c_str());
  EXPECT_GE(a.coverage, 0.85);
  EXPECT_LE(a.median_rel_error, 0.02);
  EXPECT_LE(a.wrong_10_percent, 0.02);
  EXPECT_LE(a.false_depth_rate, 0.01);
}

// The studio's lenses distort (k1 = -0.14 on the wide ones): with the distortion in the
// calibration depth is right; the same images matched as if the lenses were ideal are not.
TEST(Trinocular, LensDistortionIsCorrected) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  const int id = 2;
  ti::core::Cluster ideal = rig.clusters[id];
  for (ti::core::Camera& c : ideal.cameras)
    c.distortion = {};
  ti::studio::StudioSettings settings;
  settings.cluster = id;
  ti::studio::Studio studio(settings, rig);
  TrinocularDepth right(rig.clusters[id]), wrong(ideal);
  DepthAccuracyPool right_pool, wrong_pool;
  std::uint64_t key = 1;
  for (int i = 0; i < 10; ++i) {
    const ti::studio::StudioFrame f = studio.render_empty(i / 15.0, key++);
    ti::core::RgbdFrame out;
    right.process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, out);
    wrong.process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, out);
  }
  for (double t : {2.0, 7.0, 11.0}) {
    const ti::studio::StudioFrame f =
        studio.render(t, key++, ti::studio::StudioOutput::kCluster, true);
    ti::core::RgbdFrame a, b;
    right.process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, a);
    wrong.process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour, b);
    right_pool.add(a.depth_mm, f.images.true_depth_mm);
    wrong_pool.add(b.depth_mm, f.images.true_depth_mm);
  }
  const DepthAccuracy r = right_pool.result(), w = wrong_pool.result();
  std::printf("with distortion: %s\nwithout: %s\n", r.summary().c_str(), w.summary().c_str());
  EXPECT_LE(r.median_rel_error, 0.02);
  EXPECT_LE(r.wrong_10_percent, 0.02);
  EXPECT_GT(w.median_rel_error, 1.5 * r.median_rel_error);
  EXPECT_GT(w.p95_rel_error, 2 * r.p95_rel_error);
}

// The accuracy target on real images: Tsukuba, centre view against its ground truth.
TEST(Trinocular, TsukubaWithinOnePixel) {
  TI_REQUIRE_SHARED_DATA(ti::test::tsukuba_dir());
  const cv::Mat truth = ti::test::read_gray(ti::test::tsukuba_dir() / "truedisp.row3.col3.pgm");
  ASSERT_FALSE(truth.empty());
  for (auto [second, third] : {std::pair{4, 2}, std::pair{5, 1}}) {
    const ti::core::Cluster cl = ti::test::tsukuba_cluster(second, third);
    TrinocularDepth depth(
        cl, {.background = {.mode = BackgroundMode::kNone},
             .matcher = {.min_depth_m = 3.0, .max_depth_m = 20.0, .fill_holes = true}});
    const std::array<cv::Mat, 3> gray = {ti::test::read_gray(ti::test::tsukuba_view(3)),
                                         ti::test::read_gray(ti::test::tsukuba_view(second)),
                                         ti::test::read_gray(ti::test::tsukuba_view(third))};
    ti::core::RgbdFrame out;
    const TrinocularStats s =
        depth.process(gray, ti::test::read_rgb(ti::test::tsukuba_view(3)), out);
    const ti::test::DisparityScore score = ti::test::score_tsukuba(out.depth_mm, truth);
    std::printf(
        "col3 + col%d/col%d: %d hypotheses, %d known pixels, %.2f %% off by > 1 px "
        "(%d without depth); uniqueness %d, cross check %d, speckles %d, filled %d\n",
        second, third, s.match.hypotheses, score.known, 100 * score.bad_rate(), score.missing,
        s.match.not_unique, s.match.inconsistent, s.match.speckles, s.match.filled);
    EXPECT_LE(score.bad_rate(), 0.05);
  }
}

namespace {

// A Tsukuba-like collinear cluster at any image size, with the colour camera of its own size and
// place (so that its projections fall near and beyond its borders).
// With `k1`, the focal length is twice the width, so that the distortion bends the small image.
ti::core::Cluster small_cluster(int w, int h, int colour_w, int colour_h, double k1 = 0) {
  ti::core::Cluster cl;
  cl.camera(CameraRole::kReference) = ti::test::tsukuba_camera(3, w, h);
  cl.camera(CameraRole::kSecond) = ti::test::tsukuba_camera(4, w, h);
  cl.camera(CameraRole::kThird) = ti::test::tsukuba_camera(2, w, h);
  cl.camera(CameraRole::kColour) = ti::test::tsukuba_camera(3, colour_w, colour_h);
  cl.camera(CameraRole::kColour).extrinsics.translation_m = Eigen::Vector3d(0.03, 0.02, 0);
  if (k1 != 0)
    for (ti::core::Camera& c : cl.cameras) {
      c.distortion.k1 = k1;
      c.intrinsics.fx = c.intrinsics.fy = 2.0 * w;
    }
  return cl;
}

// What every output must satisfy, whatever the input: the reference camera's size, depth only
// inside the searched range, colour only where there is depth, and counts that add up.
void expect_sane_output(const TrinocularDepth& depth, const TrinocularStats& s,
                        const ti::core::RgbdFrame& out, const std::string& what) {
  const ti::core::Camera& ref = depth.cluster().camera(CameraRole::kReference);
  ASSERT_EQ(out.depth_mm.type(), CV_16UC1) << what;
  ASSERT_EQ(out.colour.type(), CV_8UC3) << what;
  ASSERT_EQ(out.depth_mm.size(), cv::Size(ref.width, ref.height)) << what;
  ASSERT_EQ(out.colour.size(), cv::Size(ref.width, ref.height)) << what;
  const TrinocularMatcher m(depth.geometry(), depth.options().matcher);
  // Hypotheses 1 to n - 2 can win, refined by at most half a step (the last one may lie a little
  // beyond min-depth).
  // The reference camera's z is the rectified z times the depth factor of the pixel.
  const double lo = 1000 / m.inverse_depth(m.hypotheses() - 1.5);
  const double hi = 1000 / m.inverse_depth(0.5);
  const cv::Mat factor = make_rectification_maps(depth.cluster(), depth.geometry()).depth_factor;
  int with_depth = 0;
  for (int y = 0; y < out.depth_mm.rows; ++y)
    for (int x = 0; x < out.depth_mm.cols; ++x) {
      const int mm = out.depth_mm.at<std::uint16_t>(y, x);
      const double k = factor.at<float>(y, x);
      if (mm) {
        ++with_depth;
        EXPECT_TRUE(mm >= k * lo - 1 && mm <= k * hi + 1)
            << what << ": " << mm << " mm at " << x << "," << y;
      } else {
        EXPECT_EQ(out.colour.at<cv::Vec3b>(y, x), cv::Vec3b(0, 0, 0)) << what;
      }
    }
  EXPECT_EQ(s.depth_pixels, with_depth) << what;
  EXPECT_LE(s.colour_hidden, s.depth_pixels) << what;
  const MatchStats& ms = s.match;
  EXPECT_EQ(ms.foreground, ms.out_of_range + ms.not_unique + ms.inconsistent + ms.matched +
                               ms.speckles - ms.filled)
      << what;
}

}  // namespace

// Tiny images (the caps allow 1x1), odd sizes, distortion, shifts wider than the image, every
// pixel foreground (the mask touching the border), a single searched pixel, and no foreground.
TEST(Trinocular, TinyAndDegenerateImages) {
  cv::RNG rng(7);
  for (auto [w, h] :
       {std::pair{1, 1}, std::pair{2, 3}, std::pair{4, 4}, std::pair{5, 5}, std::pair{6, 5},
        std::pair{8, 6}, std::pair{9, 7}, std::pair{17, 11}, std::pair{41, 29}})
    for (double k1 : {0.0, -0.2})
      for (bool fill : {false, true}) {
        const std::string what = std::to_string(w) + "x" + std::to_string(h) +
                                 " k1=" + std::to_string(k1) + (fill ? " fill" : "");
        const ti::core::Cluster cl = small_cluster(w, h, std::max(1, w / 2 + 1), h + 1, k1);
        TrinocularOptions o;
        o.background = {.mode = BackgroundMode::kNone};
        o.matcher = {.min_depth_m = 3, .max_depth_m = 20, .fill_holes = fill};
        TrinocularDepth depth(cl, o);
        // A textured fronto-parallel plane at 6 m: 10 px of disparity, more than some images
        // are wide.
        constexpr int kDisparity = 10, kPad = 2 * kDisparity;
        cv::Mat wide(h, w + 2 * kPad, CV_8U);
        rng.fill(wide, cv::RNG::UNIFORM, 0, 256);
        cv::GaussianBlur(wide, wide, {0, 0}, 1.2);
        const std::array<cv::Mat, 3> gray = {
            wide.colRange(kPad, kPad + w).clone(),
            wide.colRange(kPad + kDisparity, kPad + kDisparity + w).clone(),
            wide.colRange(kPad - kDisparity, kPad - kDisparity + w).clone()};
        const ti::core::Camera& cc = cl.camera(CameraRole::kColour);
        cv::Mat colour(cc.height, cc.width, CV_8UC3);
        rng.fill(colour, cv::RNG::UNIFORM, 0, 256);
        ti::core::RgbdFrame out;
        const TrinocularStats s = depth.process(gray, colour, out);
        expect_sane_output(depth, s, out, what);
        const RectifiedGeometry& g = depth.geometry();
        if (k1 == 0) {
          // Parallel ideal cameras: the rectified grid is the image, all of it seen, and every
          // pixel off the 5 x 5 census border is searched.
          EXPECT_EQ(g.width, w) << what;
          EXPECT_EQ(g.height, h) << what;
          EXPECT_EQ(s.match.foreground, std::max(0, w - 4) * std::max(0, h - 4)) << what;
        }
        if (k1 == 0 && w >= 41) {
          int right = 0;
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
              right += std::abs(out.depth_mm.at<std::uint16_t>(y, x) - 6000) < 60;
          EXPECT_GT(right, s.match.foreground / 2) << what;
        }
        if (w < 5 || h < 5) {
          EXPECT_EQ(s.depth_pixels, 0) << what;
        }
      }

  // The studio's L-shaped triplets (vertical shifts, rotated cameras, distortion) at its smallest
  // sizes.
  for (auto [w, h] : {std::pair{16, 16}, std::pair{17, 19}, std::pair{33, 25}})
    for (int id : {0, 6}) {
      const std::string what = "studio cluster " + std::to_string(id) + " " + std::to_string(w) +
                               "x" + std::to_string(h);
      const ti::core::Cluster cl =
          ti::studio::make_studio_rig({.width = w, .height = h}).clusters[id];
      TrinocularOptions o;
      o.background.mode = BackgroundMode::kNone;
      TrinocularDepth depth(cl, o);
      std::array<cv::Mat, 3> gray;
      for (cv::Mat& g : gray) {
        g.create(h, w, CV_8U);
        rng.fill(g, cv::RNG::UNIFORM, 0, 256);
      }
      cv::Mat colour(h, w, CV_8UC3);
      rng.fill(colour, cv::RNG::UNIFORM, 0, 256);
      ti::core::RgbdFrame out;
      const TrinocularStats s = depth.process(gray, colour, out);
      expect_sane_output(depth, s, out, what);
    }

  // Background subtraction on small images: a flat plate, then the plate again (no foreground),
  // then texture everywhere (everything foreground, up to the borders), twice.
  for (auto [w, h] : {std::pair{1, 1}, std::pair{5, 5}, std::pair{8, 6}, std::pair{23, 17}}) {
    const std::string what = "background " + std::to_string(w) + "x" + std::to_string(h);
    const ti::core::Cluster cl = small_cluster(w, h, w, h);
    TrinocularOptions o;
    o.background = {.mode = BackgroundMode::kAdaptive, .learn_frames = 2};
    o.matcher = {.min_depth_m = 3, .max_depth_m = 20};
    TrinocularDepth depth(cl, o);
    const cv::Mat flat(h, w, CV_8U, cv::Scalar(100));
    const cv::Mat flat_rgb(h, w, CV_8UC3, cv::Scalar(100, 100, 100));
    ti::core::RgbdFrame out;
    for (int i = 0; i < 2; ++i) {
      const TrinocularStats s = depth.process({flat, flat, flat}, flat_rgb, out);
      EXPECT_TRUE(s.learning) << what;
      EXPECT_EQ(out.valid_pixels(), 0) << what;
    }
    TrinocularStats s = depth.process({flat, flat, flat}, flat_rgb, out);
    EXPECT_FALSE(s.learning) << what;
    EXPECT_EQ(s.match.foreground, 0) << what;
    EXPECT_EQ(out.valid_pixels(), 0) << what;
    expect_sane_output(depth, s, out, what + " empty");
    for (int i = 0; i < 2; ++i) {
      std::array<cv::Mat, 3> gray;
      for (cv::Mat& g : gray) {
        g.create(h, w, CV_8U);
        rng.fill(g, cv::RNG::UNIFORM, 0, 60);  // far below the plate: foreground
      }
      s = depth.process(gray, flat_rgb, out);
      EXPECT_EQ(s.match.foreground, std::max(0, w - 4) * std::max(0, h - 4)) << what;
      expect_sane_output(depth, s, out, what + " full");
    }
  }
}

// Calibrations that parse but cannot be matched are errors, not undefined behaviour: focal
// lengths or baselines so large that the image size or the number of hypotheses overflow.
TEST(Trinocular, ExtremeCalibrationsAreErrors) {
  ti::core::Cluster cl = small_cluster(8, 6, 8, 6);
  cl.camera(CameraRole::kSecond).intrinsics.fx = 1e15;
  cl.camera(CameraRole::kSecond).intrinsics.fy = 1e15;
  EXPECT_THROW(TrinocularDepth{cl}, ti::core::Error);
  cl = small_cluster(8, 6, 8, 6);
  cl.camera(CameraRole::kSecond).extrinsics.translation_m = Eigen::Vector3d(1e12, 0, 0);
  EXPECT_THROW(TrinocularDepth{cl}, ti::core::Error);
}

// The rig file of docs/stereo.md's example pipeline is the calibration the Tsukuba tests use.
TEST(Trinocular, TsukubaExampleRigFileDescribesTheImages) {
  const ti::core::Rig rig =
      ti::io::load_rig(ti::test::source_root() / "docs/examples/tsukuba.yaml");
  ASSERT_EQ(rig.clusters.size(), 1u);
  EXPECT_EQ(rig.clusters[0], ti::test::tsukuba_cluster(4, 2, 0));
}
