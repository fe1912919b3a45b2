// Reproducible random point clouds for tests and benchmarks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>

#include "core/point_cloud.h"

namespace ti::test {

// `n` points uniformly in a 4 m cube centred 1 m above the floor, random colours and, when
// `with_cluster`, cluster indices 0..11. The same seed gives the same cloud.
inline core::PointCloud random_cloud(std::size_t n, unsigned seed, bool with_cluster = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-2.0f, 2.0f);
  core::PointCloud c;
  c.set_has_cluster(with_cluster);
  c.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    c.push_back({pos(rng), pos(rng) + 1.0f, pos(rng)},
                {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()),
                 static_cast<std::uint8_t>(rng())},
                static_cast<std::uint8_t>(rng() % 12));
  return c;
}

}  // namespace ti::test
