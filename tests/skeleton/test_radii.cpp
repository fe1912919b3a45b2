// Link radii measured from a cloud (lib/skeleton/radii.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/shared_data.h"
#include "common/tracking_sources.h"
#include "core/error.h"
#include "skeleton/radii.h"
#include "skeleton/tracker.h"

namespace {

using ti::core::Link;
using ti::core::PointCloud;
using ti::core::Skeleton;
using ti::skeleton::measure_radii;
using ti::skeleton::RadiusOptions;

// Points on the wall of the cylinder of axis a-b and radius r, `n` of them at random.
void add_cylinder(PointCloud& cloud, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                  int n, std::mt19937& rng) {
  const Eigen::Vector3d u = (b - a).normalized();
  const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
  std::uniform_real_distribution<double> t(0, 1), phi(0, 2 * M_PI);
  for (int i = 0; i < n; ++i) {
    const double f = phi(rng);
    const Eigen::Vector3d p = a + t(rng) * (b - a) + r * (std::cos(f) * e1 + std::sin(f) * e2);
    cloud.push_back(p.cast<float>(), {128, 128, 128});
  }
}

// A torso 15 cm thick with an arm 4 cm thick hanging 21 cm from its axis (1 cm of air between
// them), and a head of 9 cm: all links start 5 cm thick.
Skeleton three_links() {
  Skeleton s;
  s.links.push_back(Link{"torso", -1, {0, 1.0, 0}, {0, 1.5, 0}, 0.05});
  s.links.push_back(Link{"arm", 0, {0.21, 1.45, 0}, {0.21, 1.0, 0}, 0.05});
  s.links.push_back(Link{"head", 0, {0, 1.55, 0}, {0, 1.8, 0}, 0.05});
  return s;
}

// `s` with every radius `start_m`.
Skeleton with_radii(Skeleton s, double start_m) {
  for (Link& l : s.links)
    l.radius_m = start_m;
  return s;
}

// The surfaces of three_links()'s torso and arm at their true radii, 15 and 4 cm.
PointCloud torso_and_arm(int torso_points, int arm_points, std::mt19937& rng) {
  PointCloud cloud;
  add_cylinder(cloud, {0, 1.0, 0}, {0, 1.5, 0}, 0.15, torso_points, rng);
  add_cylinder(cloud, {0.21, 1.45, 0}, {0.21, 1.0, 0}, 0.04, arm_points, rng);
  return cloud;
}

TEST(Radii, CylindersOfKnownRadius) {
  const Skeleton s = three_links();
  std::mt19937 rng(7);
  PointCloud cloud = torso_and_arm(20000, 5000, rng);
  add_cylinder(cloud, {0, 1.55, 0}, {0, 1.8, 0}, 0.09, 5000, rng);
  const std::vector<Eigen::Isometry3d> rest(3, Eigen::Isometry3d::Identity());
  const auto m = measure_radii(cloud, s, rest);
  EXPECT_NEAR(m.skeleton.links[0].radius_m, 0.15, 0.003);
  EXPECT_NEAR(m.skeleton.links[1].radius_m, 0.04, 0.002);
  EXPECT_NEAR(m.skeleton.links[2].radius_m, 0.09, 0.002);
  for (int l = 0; l < 3; ++l)
    EXPECT_TRUE(m.measured[l]) << l;
  EXPECT_GE(m.refinements, 1);
  // Everything but the radii is the input's.
  Skeleton back = m.skeleton;
  for (int l = 0; l < 3; ++l)
    back.links[l].radius_m = s.links[l].radius_m;
  EXPECT_EQ(back, s);

  // The skeleton's radii do not matter: from 2 cm or 30 cm the result is the same.
  for (const double start : {0.02, 0.3}) {
    const auto again = measure_radii(cloud, with_radii(s, start), rest);
    for (int l = 0; l < 3; ++l)
      EXPECT_NEAR(again.skeleton.links[l].radius_m, m.skeleton.links[l].radius_m, 1e-9) << start;
  }

  // Posed: the same cloud turned and moved with the whole skeleton measures the same.
  const Eigen::Isometry3d t = Eigen::Translation3d(0.4, 0, -1.2) *
                              Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  PointCloud moved;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    moved.push_back((t * cloud.position(i).cast<double>()).cast<float>(), cloud.colour(i));
  const auto posed = measure_radii(moved, s, std::vector<Eigen::Isometry3d>(3, t));
  for (int l = 0; l < 3; ++l)
    EXPECT_NEAR(posed.skeleton.links[l].radius_m, m.skeleton.links[l].radius_m, 1e-4) << l;
}

TEST(Radii, ALinkWithoutPointsKeepsItsRadius) {
  const Skeleton s = three_links();
  std::mt19937 rng(8);
  PointCloud cloud = torso_and_arm(5000, 2000, rng);
  // No head; and points far from every axis (a wall 2 m away) belong to no link.
  for (int i = 0; i < 1000; ++i)
    cloud.push_back({2.0f, 1.0f + 0.001f * float(i), 0.0f}, {0, 0, 0});
  const std::vector<Eigen::Isometry3d> rest(3, Eigen::Isometry3d::Identity());
  const auto m = measure_radii(cloud, s, rest);
  EXPECT_TRUE(m.measured[0]);
  EXPECT_NEAR(m.skeleton.links[0].radius_m, 0.15, 0.003);
  EXPECT_TRUE(m.measured[1]);
  EXPECT_NEAR(m.skeleton.links[1].radius_m, 0.04, 0.002);
  EXPECT_FALSE(m.measured[2]);
  EXPECT_EQ(m.skeleton.links[2].radius_m, 0.05);
  EXPECT_EQ(m.points[2], 0u);
  // An unmeasured link's radius takes part in the refinements: still, from 2 cm or 30 cm the
  // measured ones come out the same.
  for (const double start : {0.02, 0.3}) {
    const auto again = measure_radii(cloud, with_radii(s, start), rest);
    for (int l = 0; l < 2; ++l)
      EXPECT_NEAR(again.skeleton.links[l].radius_m, m.skeleton.links[l].radius_m, 1e-3) << start;
    EXPECT_EQ(again.skeleton.links[2].radius_m, start);
  }

  // An empty cloud, or one of NaN only, changes nothing.
  PointCloud nan;
  nan.push_back({NAN, 0, 0}, {0, 0, 0});
  EXPECT_EQ(measure_radii(nan, s, rest).skeleton, s);
  EXPECT_EQ(measure_radii(PointCloud{}, s, rest).skeleton, s);
}

TEST(Radii, Errors) {
  const Skeleton s = three_links();
  const std::vector<Eigen::Isometry3d> rest(3, Eigen::Isometry3d::Identity());
  EXPECT_THROW(measure_radii({}, s, {}), ti::core::Error);
  auto bad = [&](auto change) {
    RadiusOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(measure_radii({}, s, rest, bad([](RadiusOptions& o) { o.quantile = 1.5; })),
               ti::core::Error);
  EXPECT_THROW(measure_radii({}, s, rest, bad([](RadiusOptions& o) { o.min_radius_m = 0; })),
               ti::core::Error);
  EXPECT_THROW(measure_radii({}, s, rest, bad([](RadiusOptions& o) { o.max_radius_m = 0.005; })),
               ti::core::Error);
  EXPECT_THROW(measure_radii({}, s, rest, bad([](RadiusOptions& o) { o.refinements = -1; })),
               ti::core::Error);
  // The tracker checks them when it is to measure.
  ti::skeleton::TrackerOptions o;
  o.radii.quantile = -1;
  EXPECT_NO_THROW(ti::skeleton::ArticulatedTracker(s, o));
  o.measure_radii = true;
  EXPECT_THROW(ti::skeleton::ArticulatedTracker(s, o), ti::core::Error);
}

// The studio's performer walking (CMU 131_02, body samples), tracked with every radius 5 cm: lost
// without measuring; with the radii measured from the first frame, about as good as with the
// studio's own radii, which the measured ones come near.
TEST(Radii, TrackingAPerformerWithMeasuredRadii) {
  ti::studio::StudioSettings settings;
  settings.motion_path = ti::test::shared_data("mocap/cmu/131_02.bvh").string();
  TI_REQUIRE_SHARED_DATA(settings.motion_path);
  const auto performer = ti::test::make_performer(settings);
  const Skeleton guessed = with_radii(performer->skeleton(), 0.05);
  const int frames = int(*performer->motion().duration_s() * 15);

  ti::skeleton::TrackerOptions options;
  options.measure_radii = true;
  ti::skeleton::ArticulatedTracker measured(guessed, options);
  const auto with =
      ti::test::run_tracking(measured, ti::test::body_source(*performer, 75000), frames, 15, 0);
  ti::test::print_summary("131_02.bvh, 5 cm radii measured", with);
  EXPECT_LE(with.mean_m, 0.015);
  EXPECT_LE(with.p95_m, 0.04);
  // Links in tight clothes measure within 15 % of the studio's radii (the thighs, under the
  // tunic, and the flat hands do not); these ones' ranges leave out the 5 cm guess.
  for (const char* name : {"pelvis", "forearm_l", "forearm_r", "foot_l", "foot_r"}) {
    const int l = performer->skeleton().require(name, "test");
    EXPECT_NEAR(measured.skeleton().links[l].radius_m, performer->skeleton().links[l].radius_m,
                0.15 * performer->skeleton().links[l].radius_m)
        << name;
  }

  ti::skeleton::ArticulatedTracker unmeasured(guessed);
  const auto without =
      ti::test::run_tracking(unmeasured, ti::test::body_source(*performer, 75000), 40, 15, 0);
  ti::test::print_summary("131_02.bvh, 5 cm radii, 40 frames", without);
  EXPECT_GT(without.mean_m, 0.03);  // the reason to measure: the goal is missed within 40 frames
  EXPECT_GT(without.mean_m, 3 * with.mean_m);
}

}  // namespace
