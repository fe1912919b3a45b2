// Fidelity to the person: a cloud (decoded, or the captured cloud itself) against the performer's
// true surface, which the studio knows. Beside the original method's measure against the captured
// cloud (rendered_quality.h), which rewards a codec for copying the capture's noise, this says how
// faithful the result is to the person (docs/metrics.md, "Fidelity to the person"):
// - the rendered PSNR (six views, full image and foreground) of the cloud against the true surface
//   drawn as a dense cloud with its true colours, both rendered the same way (one splat size);
// - the distance of the cloud's points to the true surface (a mesh): mean, median, 95th
//   percentile, maximum, in metres.
//
// lib/metrics knows nothing of the studio: the caller gives the true surface as a cloud and a
// mesh (tests/bench and the elements take them from lib/studio).
//
// Thread-safety: a TrueSurface is immutable after construction; measure_fidelity() is reentrant.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>

#include "core/point_cloud.h"
#include "rendered_quality.h"
#include "surface_distance.h"

namespace ti::metrics {

class TrueSurface {
 public:
  // `cloud`: the true surface, dense, with its true colours; `vertices` and `triangles`: the same
  // surface as a mesh. Throws core::Error for an empty cloud or a malformed mesh.
  TrueSurface(core::PointCloud cloud, std::span<const Eigen::Vector3f> vertices,
              std::span<const std::array<int, 3>> triangles);

  // The true surface from its mesh alone: `points` samples spread by area (core/mesh_samples.h,
  // seeded) coloured with the vertex colours `rgb` (0..255, clamped). Throws core::Error for a
  // malformed mesh or colours that do not match the vertices.
  static TrueSurface from_mesh(std::span<const Eigen::Vector3f> vertices,
                               std::span<const std::array<int, 3>> triangles,
                               std::span<const std::array<float, 3>> rgb,
                               std::size_t points = 400000, std::uint64_t seed = 77);

  const core::PointCloud& cloud() const { return cloud_; }
  const SurfaceDistance& mesh() const { return mesh_; }

 private:
  core::PointCloud cloud_;
  SurfaceDistance mesh_;
};

struct FidelityOptions {
  // render.point_spacing_m: the splat size both are drawn with; 0: the test cloud's estimated
  // spacing. A benchmark comparing codecs gives every codec the captured cloud's.
  render::RenderSettings render;
  render::ViewCamera camera;
  double cap_m = 0.2;              // distances beyond this count as cap_m
  std::size_t max_points = 50000;  // distances of at most this many points (an even stride)
};

struct Fidelity {
  RenderedQuality rendered;  // the test cloud against the true surface's cloud
  DistanceSummary distance;  // of the test cloud's finite points to the true mesh
};

// Throws core::Error for invalid options (render settings, camera, a cap that is not positive, no
// points allowed).
Fidelity measure_fidelity(const TrueSurface& truth, const core::PointCloud& test,
                          const FidelityOptions& options = {});

// The same, `test` drawn with the splat size of `captured` (the captured cloud of the frame,
// estimated spacing), so that every cloud measured on a frame, the captured one too, is drawn
// alike; options.render.point_spacing_m is ignored.
Fidelity measure_fidelity_as_captured(const TrueSurface& truth, const core::PointCloud& captured,
                                      const core::PointCloud& test, FidelityOptions options = {});

}  // namespace ti::metrics
