// ClosestPointMap (lib/skeleton/closest_point_map.h) against a brute-force search, on maps whose
// sides are not whole bricks; and the Morton helpers (lib/skeleton/morton.h), by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/error.h"
#include "skeleton/closest_point_map.h"
#include "skeleton/morton.h"

namespace {

using ti::skeleton::ClosestPointMap;

TEST(ClosestPointMap, AnswersTheNearestPointToTheCellCentreWithinReach) {
  // 200 random points in a 0.23 x 0.11 x 0.37 m box, 1 cm cells, 5 cm reach: 34 x 22 x 48 cells,
  // none a multiple of the 4-cell bricks on x or y.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 200; ++i)
    points.emplace_back(0.23f * u(rng), 0.11f * u(rng) - 0.5f, 0.37f * u(rng) + 1);
  const double cell = 0.01, reach = 0.05;
  const ClosestPointMap map(points, cell, reach);
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // The map's own arithmetic (ClosestPointMap's constructor and nearest()), so that cell edges
  // and distances come out the same to the last bit.
  const auto cellf = float(cell), reachf = float(reach), inv = 1 / cellf;
  const Eigen::Vector3f origin = lo - Eigen::Vector3f::Constant(reachf);
  int found = 0, empty = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3f q(0.35f * u(rng) - 0.06f, 0.23f * u(rng) - 0.56f, 0.49f * u(rng) + 0.94f);
    const Eigen::Vector3f c = (q - origin) * inv;
    const int k = map.nearest(q);
    if (!(c.minCoeff() >= 0)) {
      EXPECT_EQ(k, -1);
      continue;
    }
    const Eigen::Vector3f cell_of_q = c.array().floor();
    auto d2_to = [&](const Eigen::Vector3f& p) {
      const float dx = (cell_of_q.x() + 0.5f) * cellf + origin.x() - p.x();
      const float dy = (cell_of_q.y() + 0.5f) * cellf + origin.y() - p.y();
      const float dz = (cell_of_q.z() + 0.5f) * cellf + origin.z() - p.z();
      return dx * dx + (dy * dy + dz * dz);
    };
    int best = -1;
    float best_d2 = reachf * reachf;
    for (int p = 0; p < int(points.size()); ++p)
      if (d2_to(points[p]) < best_d2) {
        best_d2 = d2_to(points[p]);
        best = p;
      }
    if (best < 0) {
      EXPECT_EQ(k, -1) << "query " << q.transpose();
      ++empty;
      continue;
    }
    ASSERT_GE(k, 0) << "query " << q.transpose();
    EXPECT_EQ(d2_to(points[k]), best_d2) << "query " << q.transpose();  // ties: either point
    ++found;
  }
  EXPECT_GT(found, 5000);
  EXPECT_GT(empty, 1000);
}

TEST(ClosestPointMap, RefusesBadArguments) {
  const std::vector<Eigen::Vector3f> one{Eigen::Vector3f::Zero()};
  EXPECT_THROW(ClosestPointMap(one, 0, 0.05), ti::core::Error);
  EXPECT_THROW(ClosestPointMap(one, 0.01, -1), ti::core::Error);
  const std::vector<Eigen::Vector3f> far{Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(100)};
  EXPECT_THROW(ClosestPointMap(far, 0.01, 0.05, 1000), ti::core::Error);
  const std::vector<Eigen::Vector3f> nan{Eigen::Vector3f(NAN, 0, 0)};
  EXPECT_THROW(ClosestPointMap(nan, 0.01, 0.05), ti::core::Error);
}

TEST(Morton, InterleavesTheBitsOfXYAndZ) {
  using ti::skeleton::morton_code;
  EXPECT_EQ(morton_code(0, 0, 0), 0u);
  EXPECT_EQ(morton_code(1, 0, 0), 1u);
  EXPECT_EQ(morton_code(0, 1, 0), 2u);
  EXPECT_EQ(morton_code(0, 0, 1), 4u);
  EXPECT_EQ(morton_code(3, 0, 0), 9u);         // bits 0 and 3
  EXPECT_EQ(morton_code(2, 1, 3), 0b101110u);  // z1 y1 x1 z0 y0 x0 = 1 0 1 1 1 0
  EXPECT_EQ(morton_code(0x1fffff, 0, 0), 0x1249249249249249ULL);
  EXPECT_EQ(morton_code(0x1fffff, 0x1fffff, 0x1fffff), 0x7fffffffffffffffULL);
  EXPECT_EQ(morton_code(0x200000, 0, 0), 0u);  // only the low 21 bits count
}

TEST(Morton, OrdersPointsByTheirCells) {
  // Cells of 1 m from the lowest corner (0, 0, 0): cell (1, 0, 0) has code 1, (0, 1, 0) 2,
  // (1, 1, 0) 3, (0, 0, 1) 4; equal codes keep their order, and the point that is not finite
  // comes last.
  const std::vector<Eigen::Vector3f> points{
      {0.5f, 0.5f, 1.5f}, {1.5f, 1.5f, 0.5f}, {0.5f, 1.5f, 0.5f}, {NAN, 0, 0},
      {1.5f, 0.5f, 0.5f}, {0, 0, 0},          {0.2f, 0.9f, 0.1f}};
  const std::vector<std::uint32_t> expected{5, 6, 4, 2, 1, 0, 3};
  EXPECT_EQ(ti::skeleton::morton_order(points, 1.0), expected);
}

}  // namespace
