#include "fidelity.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/mesh_samples.h"
#include "render/splat_renderer.h"

namespace ti::metrics {
namespace {

core::PointCloud checked(core::PointCloud cloud) {
  if (cloud.empty())
    throw core::Error("fidelity: the true surface's cloud is empty");
  return cloud;
}

}  // namespace

TrueSurface::TrueSurface(core::PointCloud cloud, std::span<const Eigen::Vector3f> vertices,
                         std::span<const std::array<int, 3>> triangles)
    : cloud_(checked(std::move(cloud))), mesh_(vertices, triangles) {}

TrueSurface TrueSurface::from_mesh(std::span<const Eigen::Vector3f> vertices,
                                   std::span<const std::array<int, 3>> triangles,
                                   std::span<const std::array<float, 3>> rgb, std::size_t points,
                                   std::uint64_t seed) {
  return TrueSurface(core::sample_mesh(vertices, triangles, rgb, points, seed), vertices,
                     triangles);
}

Fidelity measure_fidelity(const TrueSurface& truth, const core::PointCloud& test,
                          const FidelityOptions& options) {
  if (!(options.cap_m > 0) || !std::isfinite(options.cap_m))
    throw core::Error("fidelity: the distance cap " + std::to_string(options.cap_m) +
                      " m must be positive and finite");
  if (options.max_points == 0)
    throw core::Error("fidelity: max_points must be at least 1");
  Fidelity f;
  render::RenderSettings settings = options.render;
  if (settings.point_spacing_m == 0)
    settings.point_spacing_m = render::estimate_point_spacing(test);
  f.rendered = rendered_quality(truth.cloud(), test, settings, options.camera);

  std::vector<double> distances;
  const std::size_t n = test.size();
  const std::size_t stride = (n + options.max_points - 1) / options.max_points;
  distances.reserve(n / std::max<std::size_t>(stride, 1) + 1);
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(stride, 1)) {
    const Eigen::Vector3f p = test.position(i);
    if (p.allFinite())
      distances.push_back(truth.mesh().distance(p, options.cap_m));
  }
  f.distance = summarise_distances(std::move(distances));
  return f;
}

Fidelity measure_fidelity_as_captured(const TrueSurface& truth, const core::PointCloud& captured,
                                      const core::PointCloud& test, FidelityOptions options) {
  options.render.point_spacing_m = render::estimate_point_spacing(captured);
  return measure_fidelity(truth, test, options);
}

}  // namespace ti::metrics
