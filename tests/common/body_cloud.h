// A ground-truth cloud straight from the studio's posed body: points spread uniformly over the
// mesh surface (area-weighted, seeded), coloured with the surface's albedo. Much cheaper than
// rendering and fusing 12 clusters, so long tracking runs (1000 frames) can use it; it covers the
// whole surface, also what no camera would see.
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "core/point_cloud.h"
#include "studio/body.h"
#include "studio/performer.h"

namespace ti::test {

inline core::PointCloud sample_body(const studio::PosedBody& posed, const studio::BodyMesh& body,
                                    std::size_t points, std::uint64_t seed) {
  std::vector<double> cumulative(body.triangles.size());
  double total = 0;
  for (std::size_t t = 0; t < body.triangles.size(); ++t) {
    const auto& tri = body.triangles[t];
    const Eigen::Vector3f a = posed.positions[tri[0]], b = posed.positions[tri[1]],
                          c = posed.positions[tri[2]];
    total += 0.5 * double((b - a).cross(c - a).norm());
    cumulative[t] = total;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  core::PointCloud cloud;
  cloud.reserve(points);
  for (std::size_t i = 0; i < points; ++i) {
    const double pick = u(rng) * total;
    const std::size_t t = std::size_t(std::min<std::ptrdiff_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        std::ptrdiff_t(cumulative.size()) - 1));
    double s = u(rng), r = u(rng);
    if (s + r > 1) {
      s = 1 - s;
      r = 1 - r;
    }
    const auto& tri = body.triangles[t];
    const float wa = float(1 - s - r), wb = float(s), wc = float(r);
    const Eigen::Vector3f p =
        wa * posed.positions[tri[0]] + wb * posed.positions[tri[1]] + wc * posed.positions[tri[2]];
    core::Rgb8 colour;
    const auto& ca = body.albedo[tri[0]];
    const auto& cb = body.albedo[tri[1]];
    const auto& cc = body.albedo[tri[2]];
    colour.r = std::uint8_t(wa * float(ca[0]) + wb * float(cb[0]) + wc * float(cc[0]) + 0.5f);
    colour.g = std::uint8_t(wa * float(ca[1]) + wb * float(cb[1]) + wc * float(cc[1]) + 0.5f);
    colour.b = std::uint8_t(wa * float(ca[2]) + wb * float(cb[2]) + wc * float(cc[2]) + 0.5f);
    cloud.push_back(p, colour);
  }
  return cloud;
}

}  // namespace ti::test
