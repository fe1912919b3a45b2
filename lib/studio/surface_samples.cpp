#include "surface_samples.h"

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace ti::studio {
namespace {

// `colour(v)` gives vertex v's colour as three floats; a sample's is the barycentric blend,
// rounded (and clamped to 255).
template <typename Colour>
core::PointCloud sample(const BodyMesh& body, const PosedBody& posed, std::size_t points,
                        std::uint64_t seed, Colour colour) {
  if (posed.positions.size() != body.rest_positions.size())
    throw core::Error("surface samples: the posed body has " +
                      std::to_string(posed.positions.size()) + " vertices, the mesh " +
                      std::to_string(body.rest_positions.size()));
  std::vector<double> cumulative(body.triangles.size());
  double total = 0;
  for (std::size_t t = 0; t < body.triangles.size(); ++t) {
    const auto& tri = body.triangles[t];
    const Eigen::Vector3f a = posed.positions[tri[0]], b = posed.positions[tri[1]],
                          c = posed.positions[tri[2]];
    total += 0.5 * double((b - a).cross(c - a).norm());
    cumulative[t] = total;
  }
  if (!(total > 0))
    throw core::Error("surface samples: the mesh has no area");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  core::PointCloud cloud;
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
    const auto& tri = body.triangles[t];
    const float wa = float(1 - s - r), wb = float(s), wc = float(r);
    const Eigen::Vector3f p =
        wa * posed.positions[tri[0]] + wb * posed.positions[tri[1]] + wc * posed.positions[tri[2]];
    const auto ca = colour(tri[0]), cb = colour(tri[1]), cc = colour(tri[2]);
    core::Rgb8 rgb;
    rgb.r = channel(wa * ca[0] + wb * cb[0] + wc * cc[0]);
    rgb.g = channel(wa * ca[1] + wb * cb[1] + wc * cc[1]);
    rgb.b = channel(wa * ca[2] + wb * cb[2] + wc * cc[2]);
    cloud.push_back(p, rgb);
  }
  return cloud;
}

}  // namespace

core::PointCloud sample_surface(const BodyMesh& body, const PosedBody& posed, std::size_t points,
                                std::uint64_t seed) {
  return sample(body, posed, points, seed, [&](int v) {
    const auto& a = body.albedo[std::size_t(v)];
    return std::array<float, 3>{float(a[0]), float(a[1]), float(a[2])};
  });
}

core::PointCloud sample_lit_surface(const BodyMesh& body, const PosedBody& posed,
                                    const LitBody& lit, std::size_t points, std::uint64_t seed) {
  if (lit.rgb.size() != body.rest_positions.size())
    throw core::Error("surface samples: " + std::to_string(lit.rgb.size()) +
                      " lit colours for a mesh of " + std::to_string(body.rest_positions.size()) +
                      " vertices");
  return sample(body, posed, points, seed, [&](int v) { return lit.rgb[std::size_t(v)]; });
}

}  // namespace ti::studio
