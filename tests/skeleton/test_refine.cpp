// refine_link_surface (lib/skeleton/tracking_model.h): a model moved along its normals to the
// mean of what was observed near it, checked on a flat patch whose observations scatter about a
// plane, worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "skeleton/tracking_model.h"

namespace {

using ti::skeleton::LinkSurface;

// A 10 x 10 cm patch of model points every 1 cm at height z (normals +z).
LinkSurface patch(float z) {
  LinkSurface s;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      s.points.emplace_back(0.01f * float(i), 0.01f * float(j), z);
      s.normals.emplace_back(0, 0, 1);
    }
  return s;
}

TEST(RefineLinkSurface, AThickShellCollapsesOntoItsMiddle) {
  // The model sits 1.5 cm above the truth (z = 0); the observations lie 2 cm either side of it,
  // as many on each, over the patch: every model point moves to z = 0, within a millimetre,
  // although the layer below is 3.5 cm from it and the one above 0.5 cm.
  LinkSurface s = patch(0.015f);
  std::vector<Eigen::Vector3f> seen;
  std::vector<float> weights;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      for (const float z : {0.02f, -0.02f}) {
        seen.emplace_back(0.005f * float(i), 0.005f * float(j), z);
        weights.push_back(1);
      }
    }
  ASSERT_TRUE(ti::skeleton::refine_link_surface(s, seen, weights, {}, 0.025, 3));
  ASSERT_EQ(s.points.size(), 100u);  // the same points, in the same order
  for (const Eigen::Vector3f& p : s.points)
    EXPECT_NEAR(p.z(), 0, 1e-3) << p.transpose();
  EXPECT_GE(s.map.nearest(Eigen::Vector3f(0.05f, 0.05f, 0.0f)), 0);  // the map follows
}

TEST(RefineLinkSurface, WeightsCountAndPointsWithLittleNearThemStay) {
  // Two observations on the normal line of model point (0.04, 0.04), within 2.5 cm of it
  // sideways and 5 cm along: at z = 0 with weight 3 and at z = 0.04 with weight 1: the weighted
  // mean is 1 cm. A model point 20 cm away sees nothing and stays.
  LinkSurface s = patch(0.0f);
  s.points.emplace_back(0.3f, 0.3f, 0.0f);
  s.normals.emplace_back(0, 0, 1);
  const std::vector<Eigen::Vector3f> seen = {{0.045f, 0.045f, 0.0f}, {0.045f, 0.045f, 0.04f}};
  const std::vector<float> weights = {3, 1};
  ASSERT_TRUE(ti::skeleton::refine_link_surface(s, seen, weights, {}, 0.025, 3));
  EXPECT_NEAR(s.points[44].z(), 0.01f, 1e-5);  // (0.04, 0.04)
  EXPECT_EQ(s.points.back().z(), 0.0f);
  // Below the minimum weight nothing moves.
  LinkSurface t = patch(0.0f);
  EXPECT_FALSE(ti::skeleton::refine_link_surface(t, seen, weights, {}, 0.025, 5));
  EXPECT_EQ(t.points[44].z(), 0.0f);
}

TEST(RefineLinkSurface, MismatchedWeightsOrABadRadiusAreRefused) {
  LinkSurface s = patch(0);
  const std::vector<Eigen::Vector3f> seen = {{0, 0, 0}};
  const std::vector<float> none;
  const std::vector<float> one = {1};
  EXPECT_THROW(ti::skeleton::refine_link_surface(s, seen, none, {}, 0.025, 1), ti::core::Error);
  EXPECT_THROW(ti::skeleton::refine_link_surface(s, seen, one, {}, 0, 1), ti::core::Error);
}

}  // namespace
