#include "room.h"

#include <cmath>
#include <numbers>

#include "procedural.h"

namespace ti::studio {

namespace {

using V3 = Eigen::Vector3d;
constexpr double kHalf = 3.0;      // room half width (x and z)
constexpr double kCeiling = 3.0;   // ceiling height
constexpr double kPostHalf = 2.0;  // frame posts at (+-2, +-2)
constexpr double kPostRadius = 0.05;
constexpr double kPostHeight = 2.6;

V3 floor_albedo(const V3& p) {
  // Carpet tiles 0.5 m, alternating a little, with fibre noise; yellow tape around the workspace.
  const int tx = int(std::floor(p.x() / 0.5)), tz = int(std::floor(p.z() / 0.5));
  V3 c = ((tx + tz) & 1) ? V3(92, 96, 104) : V3(104, 106, 112);
  c *= 0.8 + 0.4 * value_noise(p * 60.0);
  c *= 0.9 + 0.2 * value_noise(p * 4.0);
  const double ax = std::abs(std::abs(p.x()) - 1.0), az = std::abs(std::abs(p.z()) - 1.0);
  if ((ax < 0.025 && std::abs(p.z()) < 1.025) || (az < 0.025 && std::abs(p.x()) < 1.025))
    c = V3(210, 180, 40) * (0.9 + 0.1 * value_noise(p * 80.0));
  return c;
}

V3 wall_albedo(const V3& p, int wall) {
  // Horizontal coordinate along the wall.
  const double u = (wall < 2) ? p.z() : p.x();
  if (p.y() < 1.0) {
    // Wood panelling: vertical planks with grain.
    const double plank = std::floor(u / 0.14);
    const double shade = 0.85 + 0.3 * hash01(std::int64_t(plank), wall, 3);
    const double grain = 0.8 + 0.4 * value_noise(V3(u * 8, p.y() * 90, plank));
    V3 c = V3(150, 104, 62) * shade * grain;
    if (fract(u / 0.14) < 0.04)
      c *= 0.55;  // gaps
    return c;
  }
  static const V3 paint[4] = {V3(176, 190, 170), V3(200, 184, 160), V3(168, 180, 198),
                              V3(196, 176, 184)};
  V3 c = paint[wall] * (0.92 + 0.16 * value_noise(p * 12.0));
  // Posters: a few rectangles per wall.
  for (int k = 0; k < 4; ++k) {
    const double cu = -2.2 + 1.45 * k + 0.3 * hash01(wall, k, 1);
    const double cy = 1.75 + 0.3 * hash01(wall, k, 2);
    const double hw = 0.25 + 0.15 * hash01(wall, k, 3), hh = 0.3 + 0.15 * hash01(wall, k, 4);
    if (std::abs(u - cu) < hw && std::abs(p.y() - cy) < hh) {
      const V3 base(60 + 180 * hash01(wall, k, 5), 60 + 180 * hash01(wall, k, 6),
                    60 + 180 * hash01(wall, k, 7));
      // Bold stripes and blobs inside the poster.
      const double s = std::sin((u - cu) * (18 + 10 * hash01(wall, k, 8)) + p.y() * 7);
      return base * (0.6 + 0.4 * (s > 0)) * (0.7 + 0.6 * value_noise(V3(u * 9, p.y() * 9, k)));
    }
  }
  return c;
}

V3 ceiling_albedo(const V3& p) {
  const bool panel = fract(p.x() / 1.2) < 0.5 && fract(p.z() / 1.2) < 0.5;
  return panel ? V3(255, 255, 250) * 1.6 : V3(180, 180, 176) * (0.9 + 0.2 * value_noise(p * 8.0));
}

}  // namespace

Lighting Lighting::studio() {
  Lighting l;
  l.ambient = 0.32f;
  l.lights = {
      {Eigen::Vector3f(0.55f, 0.65f, 0.52f).normalized(), 0.55f},   // key
      {Eigen::Vector3f(-0.7f, 0.35f, -0.45f).normalized(), 0.28f},  // fill
      {Eigen::Vector3f(0.0f, 1.0f, -0.25f).normalized(), 0.22f},    // top
  };
  return l;
}

float Lighting::drift(double t_s) {
  return float(1.0 + 0.02 * std::sin(2 * std::numbers::pi * t_s / 23.0));
}

std::optional<RoomHit> trace_room(const V3& o, const V3& d, const Lighting& lighting) {
  double best = 1e30;
  V3 albedo, normal;
  auto consider_plane = [&](int axis, double value, const V3& n, int wall) {
    if (std::abs(d[axis]) < 1e-12)
      return;
    const double s = (value - o[axis]) / d[axis];
    if (s <= 1e-6 || s >= best)
      return;
    const V3 p = o + s * d;
    for (int a = 0; a < 3; ++a) {
      if (a == axis)
        continue;
      const double lim = a == 1 ? kCeiling : kHalf;
      if (p[a] < (a == 1 ? 0.0 : -lim) - 1e-9 || p[a] > lim + 1e-9)
        return;
    }
    best = s;
    normal = n;
    albedo = wall < 0 ? (wall == -1 ? floor_albedo(p) : ceiling_albedo(p)) : wall_albedo(p, wall);
  };
  consider_plane(1, 0.0, V3::UnitY(), -1);
  consider_plane(1, kCeiling, -V3::UnitY(), -2);
  consider_plane(0, kHalf, -V3::UnitX(), 0);
  consider_plane(0, -kHalf, V3::UnitX(), 1);
  consider_plane(2, kHalf, -V3::UnitZ(), 2);
  consider_plane(2, -kHalf, V3::UnitZ(), 3);
  // Posts of the camera frame: vertical cylinders.
  for (int k = 0; k < 4; ++k) {
    const double px = (k & 1) ? kPostHalf : -kPostHalf, pz = (k & 2) ? kPostHalf : -kPostHalf;
    const double ox = o.x() - px, oz = o.z() - pz;
    const double a = d.x() * d.x() + d.z() * d.z();
    if (a < 1e-12)
      continue;
    const double b = 2 * (ox * d.x() + oz * d.z());
    const double c = ox * ox + oz * oz - kPostRadius * kPostRadius;
    const double disc = b * b - 4 * a * c;
    if (disc < 0)
      continue;
    const double s = (-b - std::sqrt(disc)) / (2 * a);
    if (s <= 1e-6 || s >= best)
      continue;
    const V3 p = o + s * d;
    if (p.y() < 0 || p.y() > kPostHeight)
      continue;
    best = s;
    normal = V3(p.x() - px, 0, p.z() - pz).normalized();
    albedo = V3(40, 40, 44) * (0.8 + 0.4 * value_noise(p * 30.0));
    if (fract(p.y() / 0.3) < 0.08)
      albedo = V3(200, 60, 40);  // markings
  }
  if (best >= 1e29)
    return std::nullopt;
  const float e = lighting.irradiance(normal.cast<float>());
  return RoomHit{best, albedo * double(e)};
}

}  // namespace ti::studio
