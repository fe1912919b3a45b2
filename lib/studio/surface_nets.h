// Polygonisation of an implicit surface (a signed distance function, negative inside) by naive
// surface nets: one vertex per grid cell that the surface crosses, placed at the mean of the
// cell's edge crossings, and one quad (two triangles) per grid edge the surface crosses. The
// result is a closed triangle mesh when the surface lies inside the grid.
//
// Triangles are wound counter-clockwise seen from outside: (b - a) x (c - a) points outwards.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <vector>

namespace ti::studio {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<int, 3>> triangles;
};

struct Grid {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // position of corner (0, 0, 0)
  double step_m = 0.01;
  int nx = 0, ny = 0, nz = 0;  // number of corners along each axis
};

// `values` holds the function at every grid corner, x fastest: values[(k * ny + j) * nx + i].
TriangleMesh surface_nets(const Grid& grid, const std::vector<float>& values);

}  // namespace ti::studio
