#include "body.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <numbers>

#include "core/error.h"
#include "performer_skeleton.h"
#include "procedural.h"
#include "surface_nets.h"

namespace ti::studio {

namespace {

using V3 = Eigen::Vector3d;

enum class Part : std::uint8_t {
  kHead,
  kHair,
  kNeck,
  kTorso,
  kUpperArm,
  kForearm,
  kHand,
  kTunic,
  kLeg,
  kFoot,
};

// A rounded cone (a capsule whose radius goes from ra at a to rb at b) or an ellipsoid, in a space
// scaled by 1/scale along z (elliptical cross-sections), attached to one link.
struct Primitive {
  bool ellipsoid = false;
  bool flat_ends = false;  // a capped cone (flat ends) rounded by `rounding_m`
  double rounding_m = 0;
  V3 a, b;  // cone ends, or ellipsoid centre (a) and radii (b)
  double ra = 0, rb = 0;
  double z_scale = 1;
  double blend_m = 0.025;  // smooth-minimum radius with what came before
  int link = 0;
  Part part = Part::kTorso;
  V3 box_min, box_max;  // bounds of the surface plus blend margin
};

constexpr double kMargin = 0.05;  // also the "far" value

double sd_round_cone(const V3& p, const V3& a, const V3& b, double ra, double rb) {
  // Distance to a cone frustum with spherical caps (Inigo Quilez's rounded cone, exact).
  const V3 ba = b - a;
  const double l2 = ba.squaredNorm();
  const double rr = ra - rb;
  const double a2 = l2 - rr * rr;
  const double il2 = 1.0 / l2;
  const V3 pa = p - a;
  const double y = pa.dot(ba);
  const double z = y - l2;
  const double x2 = (pa * l2 - ba * y).squaredNorm();
  const double y2 = y * y * l2;
  const double z2 = z * z * l2;
  const double k = (rr > 0 ? 1.0 : rr < 0 ? -1.0 : 0.0) * rr * rr * x2;
  if ((z > 0 ? 1.0 : -1.0) * a2 * z2 > k)
    return std::sqrt(x2 + z2) * il2 - rb;
  if ((y > 0 ? 1.0 : -1.0) * a2 * y2 < k)
    return std::sqrt(x2 + y2) * il2 - ra;
  return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
}

double sd_capped_cone(const V3& p, const V3& a, const V3& b, double ra, double rb) {
  // Distance to a cone frustum with flat ends (Inigo Quilez's capped cone, exact).
  const double rba = rb - ra;
  const double baba = (b - a).squaredNorm();
  const double papa = (p - a).squaredNorm();
  const double paba = (p - a).dot(b - a) / baba;
  const double x = std::sqrt(std::max(0.0, papa - paba * paba * baba));
  const double cax = std::max(0.0, x - (paba < 0.5 ? ra : rb));
  const double cay = std::abs(paba - 0.5) - 0.5;
  const double k = rba * rba + baba;
  const double f = std::clamp((rba * (x - ra) + paba * baba) / k, 0.0, 1.0);
  const double cbx = x - ra - f * rba;
  const double cby = paba - f;
  const double s = (cbx < 0.0 && cay < 0.0) ? -1.0 : 1.0;
  return s * std::sqrt(std::min(cax * cax + cay * cay * baba, cbx * cbx + cby * cby * baba));
}

double sd_ellipsoid(const V3& p, const V3& c, const V3& r) {
  // Bounded approximation (exact on the surface).
  const V3 q = (p - c).cwiseQuotient(r);
  const double k0 = q.norm();
  const double k1 = (p - c).cwiseQuotient(r.cwiseProduct(r)).norm();
  return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -r.minCoeff();
}

double evaluate(const Primitive& s, const V3& p) {
  V3 q = p;
  if (s.z_scale != 1) {
    const V3 c = s.ellipsoid ? s.a : 0.5 * (s.a + s.b);
    q.z() = c.z() + (p.z() - c.z()) / s.z_scale;
  }
  const double d =
      s.ellipsoid ? sd_ellipsoid(q, s.a, s.b)
      : s.flat_ends
          ? sd_capped_cone(q, s.a, s.b, s.ra - s.rounding_m, s.rb - s.rounding_m) - s.rounding_m
          : sd_round_cone(q, s.a, s.b, s.ra, s.rb);
  return s.z_scale < 1 ? d * s.z_scale : d;
}

double smin(double a, double b, double k) {
  if (k <= 0)
    return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

void set_bounds(Primitive& s) {
  V3 lo, hi;
  if (s.ellipsoid) {
    V3 r = s.b;
    r.z() *= std::max(1.0, s.z_scale);
    lo = s.a - r;
    hi = s.a + r;
  } else {
    const double r = std::max(s.ra, s.rb) * std::max(1.0, s.z_scale);
    lo = s.a.cwiseMin(s.b) - V3::Constant(r);
    hi = s.a.cwiseMax(s.b) + V3::Constant(r);
  }
  s.box_min = lo - V3::Constant(kMargin);
  s.box_max = hi + V3::Constant(kMargin);
}

Primitive cone(int link, Part part, V3 a, V3 b, double ra, double rb, double blend = 0.025,
               double z_scale = 1) {
  Primitive s;
  s.a = a;
  s.b = b;
  s.ra = ra;
  s.rb = rb;
  s.link = link;
  s.part = part;
  s.blend_m = blend;
  s.z_scale = z_scale;
  set_bounds(s);
  return s;
}

Primitive ellipsoid(int link, Part part, V3 c, V3 r, double blend = 0.025) {
  Primitive s;
  s.ellipsoid = true;
  s.a = c;
  s.b = r;
  s.link = link;
  s.part = part;
  s.blend_m = blend;
  set_bounds(s);
  return s;
}

int need(const core::Skeleton& s, const std::string& name) {
  return s.require(name, "procedural body");
}

std::vector<Primitive> primitives(const core::Skeleton& sk) {
  const int pelvis = need(sk, "pelvis"), spine = need(sk, "spine"), chest = need(sk, "chest");
  const int neck = need(sk, "neck"), head = need(sk, "head");
  std::vector<Primitive> out;
  const V3 pj = sk.links[pelvis].joint_rest_m;
  const V3 cj = sk.links[chest].joint_rest_m;
  const V3 nj = sk.links[neck].joint_rest_m;
  const V3 hj = sk.links[head].joint_rest_m;
  // Torso.
  out.push_back(ellipsoid(pelvis, Part::kTorso, pj + V3(0, -0.02, -0.005), V3(0.16, 0.12, 0.105)));
  out.push_back(ellipsoid(spine, Part::kTorso, pj + V3(0, 0.17, 0.0), V3(0.135, 0.13, 0.095)));
  out.push_back(ellipsoid(chest, Part::kTorso, cj + V3(0, 0.11, 0.005), V3(0.16, 0.15, 0.105)));
  out.push_back(cone(chest, Part::kTorso, cj + V3(-0.15, 0.18, -0.01), cj + V3(0.15, 0.18, -0.01),
                     0.06, 0.06, 0.03));
  // Neck and head.
  out.push_back(
      cone(neck, Part::kNeck, nj + V3(0, -0.04, -0.01), nj + V3(0, 0.13, 0.0), 0.05, 0.046, 0.02));
  const V3 hc = hj + V3(0, 0.095, 0.005);
  out.push_back(ellipsoid(head, Part::kHead, hc, V3(0.077, 0.1, 0.094), 0.02));
  out.push_back(ellipsoid(head, Part::kHead, hc + V3(0, -0.06, 0.03), V3(0.056, 0.042, 0.062),
                          0.02));  // jaw
  out.push_back(cone(head, Part::kHead, hc + V3(0, 0.0, 0.085), hc + V3(0, -0.022, 0.104), 0.011,
                     0.014, 0.012));  // nose
  for (double sx : {1.0, -1.0})
    out.push_back(ellipsoid(head, Part::kHead, hc + V3(sx * 0.077, 0.0, -0.005),
                            V3(0.012, 0.03, 0.02), 0.006));  // ears
  out.push_back(
      ellipsoid(head, Part::kHair, hc + V3(0, 0.02, -0.012), V3(0.084, 0.097, 0.1), 0.006));
  // Arms and legs.
  for (const char* side : {"_l", "_r"}) {
    const std::string s = side;
    const int ua = need(sk, ("upper_arm" + s).c_str()), fa = need(sk, ("forearm" + s).c_str());
    const int ha = need(sk, ("hand" + s).c_str());
    const core::Link& u = sk.links[ua];
    const core::Link& f = sk.links[fa];
    const core::Link& h = sk.links[ha];
    out.push_back(cone(ua, Part::kUpperArm, u.joint_rest_m, u.tip_rest_m, 0.05, 0.041));
    out.push_back(cone(fa, Part::kForearm, f.joint_rest_m, f.tip_rest_m, 0.041, 0.03));
    const V3 hd = h.axis_rest();
    out.push_back(cone(ha, Part::kHand, h.joint_rest_m + 0.025 * hd, h.joint_rest_m + 0.14 * hd,
                       0.03, 0.025, 0.015, 0.6));
    const int th = need(sk, ("thigh" + s).c_str()), sh = need(sk, ("shin" + s).c_str());
    const int ft = need(sk, ("foot" + s).c_str());
    const core::Link& t = sk.links[th];
    const core::Link& n = sk.links[sh];
    const core::Link& fo = sk.links[ft];
    out.push_back(
        cone(th, Part::kLeg, t.joint_rest_m + V3(0, 0.03, 0), t.tip_rest_m, 0.085, 0.055, 0.02));
    out.push_back(cone(sh, Part::kLeg, n.joint_rest_m, n.tip_rest_m, 0.052, 0.036, 0.02));
    out.push_back(ellipsoid(sh, Part::kLeg, n.joint_rest_m + V3(0, -0.13, -0.018),
                            V3(0.05, 0.11, 0.05), 0.03));  // calf
    const V3 a = fo.joint_rest_m;
    out.push_back(cone(ft, Part::kFoot, V3(a.x(), 0.045, a.z() - 0.04),
                       V3(fo.tip_rest_m.x(), 0.034, fo.tip_rest_m.z() + 0.01), 0.045, 0.034, 0.02));
  }
  // The tunic: a flared skirt from the waist to mid-thigh, slightly flattened front to back.
  Primitive tunic = cone(pelvis, Part::kTunic, pj + V3(0, 0.11, 0), pj + V3(0, -0.33, 0), 0.168,
                         0.25, 0.004, 0.85);
  tunic.flat_ends = true;
  tunic.rounding_m = 0.012;
  out.push_back(tunic);
  return out;
}

double noise(const V3& p) {
  return value_noise(p);
}

// Albedo in 0..255 of a material at rest position p (normal n, head centre hc).
V3 albedo(Material m, const V3& p, const V3& n, const V3& hc) {
  switch (m) {
    case Material::kShirt: {
      // Navy plaid with red bands, thin yellow lines, fabric grain and fold shading.
      V3 c(38, 62, 128);
      const double a = fract(p.x() * 9.0 + 0.3), b = fract(p.y() * 9.0 + 0.1);
      if (a < 0.22 || b < 0.22)
        c = V3(160, 42, 44);
      if (a < 0.22 && b < 0.22)
        c = V3(205, 195, 182);
      if (std::abs(a - 0.6) < 0.05 || std::abs(b - 0.6) < 0.05)
        c = V3(206, 182, 70);
      c *= 0.82 + 0.36 * noise(p * 140.0);
      c *= 0.78 + 0.22 * noise(V3(p.x() * 14, p.y() * 30, p.z() * 14));
      return c;
    }
    case Material::kTunic: {
      // Terracotta with cream flowers in green rings, pleat shading.
      const double theta = std::atan2(p.x(), p.z());
      const double s = theta * 0.2 / 0.06, v = p.y() / 0.06;
      const double fs = fract(s + (int(std::floor(v)) % 2 ? 0.5 : 0.0)) - 0.5, fv = fract(v) - 0.5;
      const double r = std::sqrt(fs * fs + fv * fv);
      V3 c(178, 88, 46);
      if (r < 0.28)
        c = V3(232, 212, 160);
      else if (r < 0.38)
        c = V3(44, 96, 58);
      c *= 0.84 + 0.16 * std::sin(theta * 24.0);
      c *= 0.85 + 0.3 * noise(p * 120.0);
      return c;
    }
    case Material::kLeggings: {
      V3 c(52, 56, 72);
      if (std::abs(n.x()) > 0.92 && p.y() > 0.12 && p.y() < 0.6)
        c = V3(196, 198, 204);  // side stripe
      c *= 0.75 + 0.5 * noise(V3(p.x() * 90, p.y() * 30, p.z() * 90));
      return c;
    }
    case Material::kShoes: {
      V3 c = p.y() < 0.016 ? V3(222, 220, 214) : V3(34, 32, 38);
      if (p.y() > 0.05 && p.z() > 0.0 && fract(p.z() * 40) < 0.35)
        c = V3(235, 235, 235);  // laces
      return c * (0.85 + 0.3 * noise(p * 100.0));
    }
    case Material::kHair: {
      V3 c(62, 40, 24);
      return c * (0.55 + 0.7 * noise(V3(p.x() * 220, p.y() * 14, p.z() * 220)));
    }
    case Material::kSkin:
      break;
  }
  V3 c(222, 170, 136);
  c *= 0.9 + 0.14 * noise(p * 18.0);
  if (noise(p * 110.0) > 0.78)
    c *= 0.86;  // freckles
  // Face, on the front of the head (face coordinates relative to the head centre).
  const V3 q = p - hc;
  if (q.z() > 0.04 && q.y() > -0.1) {
    for (double sx : {1.0, -1.0}) {
      const double ex = q.x() - sx * 0.034, ey = q.y() - 0.012;
      const double e = std::sqrt(ex * ex + ey * ey * 2.2);
      if (e < 0.009)
        return V3(48, 34, 26);  // iris
      if (e < 0.017)
        return V3(236, 232, 226);
      const double bx = q.x() - sx * 0.036, by = q.y() - 0.034;
      if (std::abs(by + 0.06 * bx * bx * 40) < 0.005 && std::abs(bx) < 0.022)
        return V3(70, 46, 30);
    }
    if (std::abs(q.y() + 0.05) < 0.007 && std::abs(q.x()) < 0.024)
      return V3(168, 70, 72);  // lips
  }
  return c;
}

Material material_of(Part part, int link, const core::Skeleton& sk, const V3& p) {
  switch (part) {
    case Part::kHead:
    case Part::kNeck:
    case Part::kHand:
      return Material::kSkin;
    case Part::kHair:
      return Material::kHair;
    case Part::kTorso:
    case Part::kUpperArm:
      return Material::kShirt;
    case Part::kForearm: {
      const core::Link& l = sk.links[link];
      const double t = (p - l.joint_rest_m).dot(l.axis_rest()) / l.length_m();
      return t < 0.45 ? Material::kShirt : Material::kSkin;  // rolled-up sleeves
    }
    case Part::kTunic:
      return Material::kTunic;
    case Part::kLeg:
      return Material::kLeggings;
    case Part::kFoot:
      return Material::kShoes;
  }
  return Material::kSkin;
}

struct Evaluation {
  double distance;
  int dominant;  // primitive with the smallest distance
};

Evaluation evaluate_all(const std::vector<Primitive>& prims, const V3& p,
                        std::vector<double>* per_primitive = nullptr) {
  double d = kMargin;
  double best = kMargin;
  int dominant = -1;
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const Primitive& s = prims[i];
    double di = kMargin;
    if ((p.array() >= s.box_min.array()).all() && (p.array() <= s.box_max.array()).all()) {
      di = evaluate(s, p);
      d = smin(d, di, s.blend_m);
      if (di < best) {
        best = di;
        dominant = int(i);
      }
    }
    if (per_primitive)
      (*per_primitive)[i] = di;
  }
  return {d, dominant};
}

}  // namespace

double body_distance(const core::Skeleton& skeleton, const Eigen::Vector3d& p) {
  return evaluate_all(primitives(skeleton), p).distance;
}

// Long as one piece: primitives, grid, field, surface and skin weights, each from the last.
BodyMesh make_procedural_body(const core::Skeleton& skeleton, const BodyOptions& options) {
  skeleton.validate();
  if (!(options.voxel_m >= 0.003 && options.voxel_m <= 0.05))
    throw core::Error("procedural body: voxel size " + std::to_string(options.voxel_m) +
                      " m is outside 0.003..0.05 m");
  const std::vector<Primitive> prims = primitives(skeleton);
  V3 lo = V3::Constant(1e9), hi = V3::Constant(-1e9);
  for (const Primitive& s : prims) {
    lo = lo.cwiseMin(s.box_min);
    hi = hi.cwiseMax(s.box_max);
  }
  Grid grid;
  grid.step_m = options.voxel_m;
  grid.origin_m = lo;
  const V3 extent = hi - lo;
  grid.nx = int(std::ceil(extent.x() / grid.step_m)) + 1;
  grid.ny = int(std::ceil(extent.y() / grid.step_m)) + 1;
  grid.nz = int(std::ceil(extent.z() / grid.step_m)) + 1;
  std::vector<float> values(std::size_t(grid.nx) * grid.ny * grid.nz);
  for (int k = 0; k < grid.nz; ++k)
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i) {
        const V3 p = lo + grid.step_m * V3(i, j, k);
        values[(std::size_t(k) * grid.ny + j) * grid.nx + i] =
            float(evaluate_all(prims, p).distance);
      }
  TriangleMesh tm = surface_nets(grid, values);

  BodyMesh body;
  body.triangles = std::move(tm.triangles);
  const std::size_t n = tm.positions.size();
  body.rest_positions.resize(n);
  body.rest_normals.resize(n);
  body.weight_links.resize(n);
  body.weights.resize(n);
  body.albedo.resize(n);
  body.material.resize(n);
  body.hem.resize(n);
  body.breath.resize(n);

  const int pelvis = skeleton.find("pelvis");
  const int thigh_l = skeleton.find("thigh_l"), thigh_r = skeleton.find("thigh_r");
  const V3 head_centre = skeleton.links[need(skeleton, "head")].joint_rest_m + V3(0, 0.095, 0.005);
  const double waist_y = skeleton.links[pelvis].joint_rest_m.y() + 0.08;
  const double hem_y = skeleton.links[pelvis].joint_rest_m.y() - 0.33;
  std::vector<double> per(prims.size());
  std::vector<double> link_distance(skeleton.links.size());
  const double h = 1e-4;
  for (std::size_t v = 0; v < n; ++v) {
    V3 p = tm.positions[v].cast<double>();
    // Move onto the surface (two Newton steps along the gradient) and take the normal there.
    V3 grad = V3::UnitY();
    for (int it = 0; it < 3; ++it) {
      const double d = evaluate_all(prims, p).distance;
      for (int a = 0; a < 3; ++a) {
        V3 e = V3::Zero();
        e[a] = h;
        grad[a] =
            (evaluate_all(prims, p + e).distance - evaluate_all(prims, p - e).distance) / (2 * h);
      }
      const double g2 = grad.squaredNorm();
      if (it < 2 && g2 > 1e-12)
        p -= std::clamp(d, -grid.step_m, grid.step_m) * grad / g2;
    }
    const V3 normal = grad.norm() > 1e-12 ? grad.normalized() : V3::UnitY();
    const Evaluation e = evaluate_all(prims, p, &per);
    const Primitive& dom = prims[std::max(e.dominant, 0)];
    const Material m = material_of(dom.part, dom.link, skeleton, p);

    // Skinning weights from how close each link's primitives pass.
    std::fill(link_distance.begin(), link_distance.end(), 1e9);
    for (std::size_t i = 0; i < prims.size(); ++i)
      link_distance[prims[i].link] = std::min(link_distance[prims[i].link], per[i]);
    const double dmin = *std::min_element(link_distance.begin(), link_distance.end());
    std::vector<std::pair<double, int>> cand;
    for (int l = 0; l < skeleton.size(); ++l) {
      const double x = link_distance[l] - dmin;
      if (x < 0.04)
        cand.push_back({std::exp(-x / 0.01), l});
    }
    float hem = 0;
    if (m == Material::kTunic) {
      // The tunic hangs from the hips and is pushed by the thighs towards the hem.
      hem = float(std::pow(std::clamp((waist_y - p.y()) / (waist_y - hem_y), 0.0, 1.0), 1.5));
      const double side = 1.0 / (1.0 + std::exp(-p.x() / 0.03));  // 1 on the left (+x)
      cand = {{1.0 - 0.5 * hem, pelvis},
              {0.5 * hem * side, thigh_l},
              {0.5 * hem * (1 - side), thigh_r}};
    }
    std::sort(cand.begin(), cand.end(), [](auto& a, auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    if (cand.size() > BodyMesh::kMaxInfluences)
      cand.resize(BodyMesh::kMaxInfluences);
    double sum = 0;
    for (auto& c : cand)
      sum += c.first;
    for (int i = 0; i < BodyMesh::kMaxInfluences; ++i) {
      const bool used = i < int(cand.size()) && cand[i].first > 0;
      body.weight_links[v][i] = std::uint8_t(used ? cand[i].second : cand.front().second);
      body.weights[v][i] = used ? float(cand[i].first / sum) : 0.0f;
    }

    const V3 c = albedo(m, p, normal, head_centre);
    for (int ch = 0; ch < 3; ++ch)
      body.albedo[v][ch] = std::uint8_t(std::clamp(std::lround(c[ch]), 0l, 255l));
    body.rest_positions[v] = p.cast<float>();
    body.rest_normals[v] = normal.cast<float>();
    body.material[v] = m;
    body.hem[v] = hem;
    // Breathing: the chest and belly, more on the front.
    const double chest_y = skeleton.links[need(skeleton, "chest")].joint_rest_m.y();
    const bool torso = dom.part == Part::kTorso;
    body.breath[v] = torso ? float(smoothstep(waist_y, chest_y, p.y()) *
                                   (1 - smoothstep(chest_y + 0.12, chest_y + 0.22, p.y())) *
                                   (0.5 + 0.5 * std::max(0.0, normal.z())))
                           : 0.0f;
  }
  return body;
}

std::shared_ptr<const BodyMesh> shared_performer_body(const BodyOptions& options) {
  static std::mutex mutex;
  static std::map<double, std::weak_ptr<const BodyMesh>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  std::weak_ptr<const BodyMesh>& slot = cache[options.voxel_m];
  if (auto body = slot.lock())
    return body;
  auto body = std::make_shared<const BodyMesh>(make_procedural_body(performer_skeleton(), options));
  slot = body;
  return body;
}

void dress_body(const core::Skeleton& skeleton, BodyMesh& body) {
  const std::size_t n = body.rest_positions.size();
  body.albedo.resize(n);
  body.material.resize(n);
  body.hem.assign(n, 0.0f);
  body.breath.assign(n, 0.0f);
  const int head = need(skeleton, "head");
  const core::Link& hl = skeleton.links[head];
  const V3 head_centre = 0.5 * (hl.joint_rest_m + hl.tip_rest_m);
  const double chest_y = skeleton.links[need(skeleton, "chest")].joint_rest_m.y();
  const double waist_y = skeleton.links[need(skeleton, "spine")].joint_rest_m.y();
  for (std::size_t v = 0; v < n; ++v) {
    const V3 p = body.rest_positions[v].cast<double>();
    const V3 nrm = body.rest_normals[v].cast<double>();
    const std::string& link = skeleton.links[body.weight_links[v][0]].name;
    Material m = Material::kSkin;
    auto starts = [&](const char* prefix) { return link.rfind(prefix, 0) == 0; };
    if (starts("spine") || starts("chest") || starts("upper_arm")) {
      m = Material::kShirt;
    } else if (starts("pelvis") || starts("thigh") || starts("shin")) {
      m = Material::kLeggings;
    } else if (starts("foot")) {
      m = Material::kShoes;
    } else if (starts("forearm")) {
      const core::Link& l = skeleton.links[body.weight_links[v][0]];
      const double t = (p - l.joint_rest_m).dot(l.axis_rest()) / l.length_m();
      m = t < 0.45 ? Material::kShirt : Material::kSkin;
    } else if (starts("head")) {
      const V3 q = p - head_centre;  // hair on the top and the back of the head
      if (q.y() > 0.03 || (q.z() < 0.0 && q.y() > -0.06) ||
          (std::abs(q.x()) > 0.055 && q.y() > -0.005 && q.z() < 0.05))
        m = Material::kHair;
    }
    const V3 c = albedo(m, p, nrm, head_centre);
    for (int ch = 0; ch < 3; ++ch)
      body.albedo[v][ch] = std::uint8_t(std::clamp(std::lround(c[ch]), 0l, 255l));
    body.material[v] = m;
    if (m == Material::kShirt && !starts("upper_arm") && !starts("forearm"))
      body.breath[v] = float(smoothstep(waist_y, chest_y, p.y()) *
                             (1 - smoothstep(chest_y + 0.12, chest_y + 0.22, p.y())) *
                             (0.5 + 0.5 * std::max(0.0, nrm.z())));
  }
}

}  // namespace ti::studio
