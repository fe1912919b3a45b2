#include "mesh_samples.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "error.h"

namespace ti::core {

PointCloud sample_mesh(std::span<const Eigen::Vector3f> positions,
                       std::span<const std::array<int, 3>> triangles,
                       std::span<const std::array<float, 3>> colours, std::size_t points,
                       std::uint64_t seed) {
  if (colours.size() != positions.size())
    throw Error("mesh samples: " + std::to_string(colours.size()) + " colours for " +
                std::to_string(positions.size()) + " vertices");
  std::vector<double> cumulative(triangles.size());
  double total = 0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    for (const int v : tri)
      if (v < 0 || std::size_t(v) >= positions.size())
        throw Error("mesh samples: triangle " + std::to_string(t) + " has vertex " +
                    std::to_string(v) + " of " + std::to_string(positions.size()));
    const Eigen::Vector3f a = positions[std::size_t(tri[0])], b = positions[std::size_t(tri[1])],
                          c = positions[std::size_t(tri[2])];
    total += 0.5 * double((b - a).cross(c - a).norm());
    cumulative[t] = total;
  }
  if (!(total > 0))
    throw Error("mesh samples: the mesh has no area");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  PointCloud cloud;
  cloud.reserve(points);
  auto channel = [](float v) { return std::uint8_t(std::clamp(v + 0.5f, 0.0f, 255.0f)); };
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
    const auto& tri = triangles[t];
    const auto ia = std::size_t(tri[0]), ib = std::size_t(tri[1]), ic = std::size_t(tri[2]);
    const float wa = float(1 - s - r), wb = float(s), wc = float(r);
    const Eigen::Vector3f p = wa * positions[ia] + wb * positions[ib] + wc * positions[ic];
    const auto &ca = colours[ia], &cb = colours[ib], &cc = colours[ic];
    Rgb8 rgb;
    rgb.r = channel(wa * ca[0] + wb * cb[0] + wc * cc[0]);
    rgb.g = channel(wa * ca[1] + wb * cb[1] + wc * cc[1]);
    rgb.b = channel(wa * ca[2] + wb * cb[2] + wc * cc[2]);
    cloud.push_back(p, rgb);
  }
  return cloud;
}

}  // namespace ti::core
