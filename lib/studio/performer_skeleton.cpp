#include "performer_skeleton.h"

#include <cmath>

namespace ti::studio {

using core::make_link;

core::Skeleton performer_skeleton() {
  using V = Eigen::Vector3d;
  core::Skeleton s;
  auto& L = s.links;
  L.push_back(make_link("pelvis", -1, V(0, 0.95, 0), V(0, 1.05, 0), 0.15));
  L.push_back(make_link("spine", 0, V(0, 1.05, 0), V(0, 1.22, 0), 0.13));
  L.push_back(make_link("chest", 1, V(0, 1.22, 0), V(0, 1.45, 0), 0.15));
  L.push_back(make_link("neck", 2, V(0, 1.45, 0), V(0, 1.55, 0), 0.055));
  L.push_back(make_link("head", 3, V(0, 1.55, 0), V(0, 1.74, 0), 0.10));
  const double c = std::sqrt(0.5);
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;  // left is +x
    const char* ua = side == 0 ? "upper_arm_l" : "upper_arm_r";
    const char* fa = side == 0 ? "forearm_l" : "forearm_r";
    const char* ha = side == 0 ? "hand_l" : "hand_r";
    const V dir(sx * c, -c, 0);
    const V shoulder(sx * 0.19, 1.42, 0);
    const V elbow = shoulder + 0.29 * dir;
    const V wrist = elbow + 0.26 * dir;
    const int ua_index = s.size();
    L.push_back(make_link(ua, 2, shoulder, elbow, 0.048));
    L.push_back(make_link(fa, ua_index, elbow, wrist, 0.040));
    L.push_back(make_link(ha, ua_index + 1, wrist, wrist + 0.18 * dir, 0.035));
  }
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const char* th = side == 0 ? "thigh_l" : "thigh_r";
    const char* sh = side == 0 ? "shin_l" : "shin_r";
    const char* ft = side == 0 ? "foot_l" : "foot_r";
    const V hip(sx * 0.09, 0.92, 0);
    const V knee(sx * 0.09, 0.49, 0);
    const V ankle(sx * 0.09, 0.08, 0);
    const int th_index = s.size();
    L.push_back(make_link(th, 0, hip, knee, 0.08));
    L.push_back(make_link(sh, th_index, knee, ankle, 0.055));
    L.push_back(make_link(ft, th_index + 1, ankle, V(sx * 0.09, 0.035, 0.16), 0.04));
  }
  return s;
}

}  // namespace ti::studio
