// Points spread over the performer's true surface: the posed body mesh sampled uniformly by area
// (seeded, so the same call gives the same points; core/mesh_samples.h), each point coloured with
// the albedo of its triangle's vertices: the tracking benchmark's "body samples". They cover the
// whole surface, also what no camera sees. (The true person that fidelity measures against is the
// same mesh with the studio's lit colours: metrics::TrueSurface::from_mesh with light_body().)
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/point_cloud.h"
#include "performer.h"

namespace ti::studio {

// `points` samples of `posed` (a pose of `body`), coloured with the albedo. Throws core::Error when
// the posed body does not match the mesh or the mesh has no area.
core::PointCloud sample_surface(const BodyMesh& body, const PosedBody& posed, std::size_t points,
                                std::uint64_t seed);

}  // namespace ti::studio
