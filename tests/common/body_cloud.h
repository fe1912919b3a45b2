// A ground-truth cloud straight from the studio's posed body: points spread uniformly over the
// mesh surface (area-weighted, seeded), coloured with the surface's albedo
// (studio/surface_samples.h). Much cheaper than rendering and fusing 12 clusters, so long tracking
// runs (1000 frames) can use it; it covers the whole surface, also what no camera would see.
#pragma once

#include <cstdint>

#include "core/point_cloud.h"
#include "studio/body.h"
#include "studio/performer.h"
#include "studio/surface_samples.h"

namespace ti::test {

inline core::PointCloud sample_body(const studio::PosedBody& posed, const studio::BodyMesh& body,
                                    std::size_t points, std::uint64_t seed) {
  return studio::sample_surface(body, posed, points, seed);
}

}  // namespace ti::test
