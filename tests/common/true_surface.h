// The studio's true person at a pose, for fidelity (metrics/fidelity.h): the posed body mesh with
// the studio's lit colours (what a perfect camera would record), as a dense cloud and a mesh.
#pragma once

#include <cstddef>

#include "metrics/fidelity.h"
#include "studio/body.h"
#include "studio/cluster_renderer.h"
#include "studio/performer.h"
#include "studio/room.h"

namespace ti::test {

inline metrics::TrueSurface true_surface(const studio::BodyMesh& body,
                                         const studio::PosedBody& posed,
                                         std::size_t points = 400000) {
  const studio::LitBody lit = studio::light_body(body, posed, studio::Lighting::studio());
  return metrics::TrueSurface::from_mesh(posed.positions, body.triangles, lit.rgb, points);
}

}  // namespace ti::test
