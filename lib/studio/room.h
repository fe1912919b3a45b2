// The studio's static surroundings and lights: a 6 x 6 x 3 m room (textured carpet with the
// workspace marked in tape, walls with wood panelling and posters, a ceiling with light panels)
// and the four posts of the 4 x 4 m camera frame. Background subtraction has to remove all of it.
//
// Lighting is fixed in the world: an ambient term and three directional lights (key, fill, top),
// Lambertian, so the performer's shading changes as they turn. A slow global drift of the light
// level (+-2 %, period 23 s) stands for mains flicker and lamp warm-up.
//
// Thread-safety: pure functions; Lighting is a value type.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace ti::studio {

struct DirectionalLight {
  Eigen::Vector3f towards_light;  // unit, world
  float intensity = 0;
};

struct Lighting {
  float ambient = 0.32f;
  std::vector<DirectionalLight> lights;
  // The studio's fixed lights.
  static Lighting studio();
  // Light level factor at time t (the slow drift).
  static float drift(double t_s);
  // Irradiance factor for a surface with unit normal n (ambient + sum of lights).
  float irradiance(const Eigen::Vector3f& n) const {
    float e = ambient;
    for (const DirectionalLight& l : lights)
      e += l.intensity * std::max(0.0f, n.dot(l.towards_light));
    return e;
  }
};

struct RoomHit {
  double distance_m;    // along the unit ray
  Eigen::Vector3d rgb;  // lit colour, 0..255 (may exceed 255 before clamping)
};

// First intersection of the ray origin + s * direction (unit) with the room, lit.
std::optional<RoomHit> trace_room(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  const Lighting& lighting);

}  // namespace ti::studio
