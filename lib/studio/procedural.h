// Small deterministic procedural-texture helpers: integer hashing and smooth value noise.
//
// Thread-safety: pure inline functions.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace ti::studio {

inline std::uint64_t mix64(std::uint64_t h) {
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 32;
  return h;
}

// Uniform in [0, 1) for a lattice point.
inline double hash01(std::int64_t x, std::int64_t y, std::int64_t z) {
  const std::uint64_t h =
      mix64(std::uint64_t(x) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(y) * 0xC2B2AE3D27D4EB4Full ^
            std::uint64_t(z) * 0x165667B19E3779F9ull);
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

// Smooth value noise in [0, 1]: lattice values blended with smoothstep weights.
inline double value_noise(const Eigen::Vector3d& p) {
  const Eigen::Vector3d f = p.array().floor();
  const Eigen::Vector3d t = p - f;
  const Eigen::Vector3d w = t.array() * t.array() * (3.0 - 2.0 * t.array());
  const auto ix = std::int64_t(f.x()), iy = std::int64_t(f.y()), iz = std::int64_t(f.z());
  double r = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double wt =
        (dx ? w.x() : 1 - w.x()) * (dy ? w.y() : 1 - w.y()) * (dz ? w.z() : 1 - w.z());
    r += wt * hash01(ix + dx, iy + dy, iz + dz);
  }
  return r;
}

inline double fract(double x) {
  return x - std::floor(x);
}

inline double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace ti::studio
