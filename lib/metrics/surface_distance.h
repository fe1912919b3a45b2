// Distance from points to a triangle mesh: how far a measured point lies from the true surface.
//
// The triangles are bucketed on a dense uniform grid over the mesh's bounding box; a query looks at
// the cells within a growing radius until the nearest triangle found is provably the nearest one
// (or the radius passes the cap), and skips triangles whose bounding sphere is farther than the
// best so far, so a point near the surface costs a few exact point-triangle distances.
//
// Thread-safety: immutable after construction; distance() is reentrant.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::metrics {

// Exact distance from p to triangle (a, b, c) (also for degenerate triangles).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class SurfaceDistance {
 public:
  // `cell_m`: grid cell edge (about the triangle size suits). Throws core::Error for indices out
  // of range, an empty mesh, a cell size that is not positive, or cells so small that the grid
  // would exceed 2^28 cells or 2^31 entries.
  SurfaceDistance(std::span<const Eigen::Vector3f> vertices,
                  std::span<const std::array<int, 3>> triangles, double cell_m = 0.01);

  // Distance from p to the nearest triangle, or `cap_m` when none is nearer than that. Throws
  // core::Error for a cap that is not a positive finite number.
  double distance(const Eigen::Vector3f& p, double cap_m = 0.1) const;

 private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> triangles_;
  // Per triangle a bounding sphere (centre, radius): a cheap lower bound of the distance.
  std::vector<Eigen::Vector4d> spheres_;
  double cell_m_;
  Eigen::Vector3d origin_;              // corner of cell (0, 0, 0)
  std::array<std::int64_t, 3> dims_{};  // cells per axis
  std::vector<std::uint32_t> start_;    // per cell, its first entry in entries_ (CSR)
  std::vector<std::uint32_t> entries_;  // triangle indices
};

// Summary of a set of distances.
struct DistanceSummary {
  std::size_t count = 0;
  double mean_m = 0, median_m = 0, p95_m = 0, max_m = 0;
  std::size_t above_1cm = 0;  // points farther than 1 cm
};
DistanceSummary summarise_distances(std::vector<double> distances_m);

}  // namespace ti::metrics
