// Points spread over a triangle mesh: sampled uniformly by area (seeded, so the same call gives
// the same points), each coloured by blending its triangle's vertex colours (rounded, clamped to
// 0..255). The studio samples its performer with it (studio/surface_samples.h), and the quality
// measures draw the true person with it (metrics/fidelity.h).
//
// Thread-safety: a pure function.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "point_cloud.h"

namespace ti::core {

// `colours`: one per vertex, 0..255 (values beyond are clamped). Throws core::Error when the
// colours do not match the vertices, a triangle's index is out of range, or the mesh has no area.
PointCloud sample_mesh(std::span<const Eigen::Vector3f> positions,
                       std::span<const std::array<int, 3>> triangles,
                       std::span<const std::array<float, 3>> colours, std::size_t points,
                       std::uint64_t seed);

}  // namespace ti::core
