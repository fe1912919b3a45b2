// The performer's body: one closed, skinned, coloured triangle mesh bound to performer_skeleton().
//
// make_procedural_body() builds it at the rest pose from an implicit surface: rounded cones and
// ellipsoids along the links (torso, limbs, head with nose and ears, hands, shoes) and a flared
// tunic around the hips, blended with a smooth minimum and polygonised by surface nets
// (surface_nets.h). Every vertex gets
// - smooth skinning weights (up to four links), from how close each link's primitives pass;
// - a material (skin, hair, shirt, tunic, leggings, shoes) and an albedo from procedural
//   patterns evaluated at the rest position (plaid shirt with fabric grain and fold shading, a
//   printed tunic, denim-like leggings, skin with tone variation and a face, hair with strands);
// - two non-rigid coefficients: `hem` (0 at the waist .. 1 at the tunic's hem), which makes the
//   tunic lag behind the hips and swing, and `breath`, how much the vertex moves with breathing.
//
// Thread-safety: value types and pure functions.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/skeleton.h"

namespace ti::studio {

enum class Material : std::uint8_t { kSkin, kHair, kShirt, kTunic, kLeggings, kShoes };

struct BodyOptions {
  double voxel_m = 0.011;  // grid step of the polygonisation: smaller = finer mesh, slower
};

struct BodyMesh {
  static constexpr int kMaxInfluences = 4;
  std::vector<Eigen::Vector3f> rest_positions;  // metres, rest pose
  std::vector<Eigen::Vector3f> rest_normals;    // unit, outwards
  std::vector<std::array<int, 3>> triangles;    // counter-clockwise seen from outside
  std::vector<std::array<std::uint8_t, kMaxInfluences>> weight_links;  // link indices
  std::vector<std::array<float, kMaxInfluences>> weights;              // sum to 1
  std::vector<std::array<std::uint8_t, 3>> albedo;                     // sRGB-ish 8 bit
  std::vector<Material> material;
  std::vector<float> hem;     // 0..1
  std::vector<float> breath;  // 0..1
};

// Gives a bound mesh (rest positions, normals, triangles and weights set) the studio's clothes:
// per vertex a material from the link that moves it most and its position (shirt on the torso
// and upper arms, sleeves rolled up on the forearms, leggings from the hips down, shoes, skin,
// hair on the back and top of the head), the albedo of that material's pattern, and breathing
// on the chest and belly. No tunic: hem stays 0. Used for bodies that are not procedural.
void dress_body(const core::Skeleton& skeleton, BodyMesh& body);

// Signed distance (metres, negative inside) of the procedural body at its rest pose.
double body_distance(const core::Skeleton& skeleton, const Eigen::Vector3d& p);

BodyMesh make_procedural_body(const core::Skeleton& skeleton, const BodyOptions& options = {});

// The procedural body of performer_skeleton(), built once per process and options and shared
// (it is immutable): twelve sources in one pipeline need one body, not twelve. Thread-safe;
// concurrent callers wait for the first one's build.
std::shared_ptr<const BodyMesh> shared_performer_body(const BodyOptions& options = {});

}  // namespace ti::studio
