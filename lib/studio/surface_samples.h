// Points spread over the performer's true surface: the posed body mesh sampled uniformly by area
// (seeded, so the same call gives the same points), each point coloured by interpolating its
// triangle's vertex colours. With the body's albedo these are the tracking benchmark's "body
// samples"; with the studio's lit colours (light_body: albedo times the light falling on each
// vertex, as a perfect camera would record it) they are the true person that decoded clouds are
// measured against (docs/metrics.md, "Fidelity to the person"). Both cover the whole surface,
// also what no camera sees.
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cluster_renderer.h"
#include "core/point_cloud.h"
#include "performer.h"

namespace ti::studio {

// `points` samples of `posed` (a pose of `body`), coloured with the albedo. Throws core::Error when
// the posed body does not match the mesh or the mesh has no area.
core::PointCloud sample_surface(const BodyMesh& body, const PosedBody& posed, std::size_t points,
                                std::uint64_t seed);

// The same, coloured with `lit` (light_body() of the same pose), clamped to 0..255.
core::PointCloud sample_lit_surface(const BodyMesh& body, const PosedBody& posed,
                                    const LitBody& lit, std::size_t points, std::uint64_t seed);

}  // namespace ti::studio
