// OccupancyGrid (lib/skeleton/occupancy_grid.h): which places have a point of the cloud in their
// cell or a neighbouring one, checked against cases worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "skeleton/occupancy_grid.h"

namespace {

using ti::skeleton::OccupancyGrid;

TEST(OccupancyGrid, APointMarksItsCellAndTheNeighbours) {
  // One point at the origin with 10 cm cells: the grid starts one cell below it, so the point's
  // cell is [0, 0.1)^3 and the marked block is [-0.1, 0.2)^3.
  OccupancyGrid g;
  const std::vector<Eigen::Vector3f> one{Eigen::Vector3f::Zero()};
  g.build(one, 0.1);
  EXPECT_TRUE(g.near({0, 0, 0}));
  EXPECT_TRUE(g.near({0.05f, 0.05f, 0.05f}));
  EXPECT_TRUE(g.near({-0.09f, 0.19f, -0.09f}));  // a corner neighbour
  EXPECT_FALSE(g.near({0.25f, 0, 0}));           // two cells away
  EXPECT_FALSE(g.near({-0.15f, 0, 0}));          // below the grid
  EXPECT_FALSE(g.near({0, 1, 0}));
  EXPECT_FALSE(g.near({NAN, 0, 0}));
}

TEST(OccupancyGrid, FarPointsAndGapsBetweenThem) {
  // Two points 1 m apart on x, 5 cm cells: everything within a cell of either is near, the
  // middle is not.
  OccupancyGrid g;
  const std::vector<Eigen::Vector3f> two{{0, 0, 0}, {1, 0, 0}};
  g.build(two, 0.05);
  EXPECT_TRUE(g.near({0.04f, 0, 0}));
  EXPECT_TRUE(g.near({0.97f, 0.02f, -0.02f}));
  EXPECT_FALSE(g.near({0.5f, 0, 0}));
  EXPECT_FALSE(g.near({0.2f, 0, 0}));
}

TEST(OccupancyGrid, EmptyAndNonFiniteInput) {
  OccupancyGrid g;
  g.build({}, 0.05);
  EXPECT_FALSE(g.near({0, 0, 0}));
  const std::vector<Eigen::Vector3f> bad{{NAN, 0, 0}, {INFINITY, 1, 1}};
  g.build(bad, 0.05);
  EXPECT_FALSE(g.near({0, 0, 0}));
  const std::vector<Eigen::Vector3f> one{{1, 1, 1}};
  g.build(one, 0);  // no cell size: nothing is near
  EXPECT_FALSE(g.near({1, 1, 1}));
}

TEST(OccupancyGrid, AHugeBoxGetsCoarserCells) {
  // Points 10 km apart with 1 cm cells would need 10^18 cells: the cells grow until the grid
  // fits, and both points are still near themselves.
  OccupancyGrid g;
  const std::vector<Eigen::Vector3f> far{{0, 0, 0}, {1e4f, 1e4f, 1e4f}};
  g.build(far, 0.01, std::size_t(1) << 20);
  EXPECT_GT(g.cell_m(), 100.f);
  EXPECT_TRUE(g.near({0, 0, 0}));
  EXPECT_TRUE(g.near({1e4f, 1e4f, 1e4f}));
}

}  // namespace
