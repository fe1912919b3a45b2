#include "surface_samples.h"

#include <string>
#include <vector>

#include "core/error.h"
#include "core/mesh_samples.h"

namespace ti::studio {

core::PointCloud sample_surface(const BodyMesh& body, const PosedBody& posed, std::size_t points,
                                std::uint64_t seed) {
  if (posed.positions.size() != body.rest_positions.size())
    throw core::Error("surface samples: the posed body has " +
                      std::to_string(posed.positions.size()) + " vertices, the mesh " +
                      std::to_string(body.rest_positions.size()));
  std::vector<std::array<float, 3>> albedo;
  albedo.reserve(body.albedo.size());
  for (const auto& a : body.albedo)
    albedo.push_back({float(a[0]), float(a[1]), float(a[2])});
  return core::sample_mesh(posed.positions, body.triangles, albedo, points, seed);
}

}  // namespace ti::studio
