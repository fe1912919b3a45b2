// A synthetic two-link body for the skeleton codec's tests: a vertical trunk (radius 12 cm,
// 0.6 m) and an arm hanging from its top (radius 5 cm, 0.5 m), sampled on a lattice of the
// cylinders' surfaces, coloured by height and angle; and a pose that moves it.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"

namespace ti::test {

struct CylinderBody {
  ti::core::Skeleton skeleton;
  CylinderBody() {
    ti::core::Link trunk;
    trunk.name = "trunk";
    trunk.joint_rest_m = {0, 1.0, 0};
    trunk.tip_rest_m = {0, 1.6, 0};
    trunk.radius_m = 0.12;
    ti::core::Link arm;
    arm.name = "arm";
    arm.parent = 0;
    arm.joint_rest_m = {0.3, 1.6, 0};
    arm.tip_rest_m = {0.3, 1.1, 0};
    arm.radius_m = 0.05;
    skeleton.links = {trunk, arm};
  }
  // Surface points in the rest pose (the arm's radius grown by `bulge_m` on its front half).
  ti::core::PointCloud rest(double bulge_m = 0, double spacing = 0.006) const {
    ti::core::PointCloud c;
    for (int l = 0; l < 2; ++l) {
      const ti::core::Link& k = skeleton.links[std::size_t(l)];
      const double len = k.length_m();
      const int rows = int(len / spacing), cols = int(2 * M_PI * k.radius_m / spacing);
      for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i) {
          const double t = 2 * M_PI * (i + 0.5 * (j % 2)) / cols, h = (j + 0.5) * len / rows;
          double r = k.radius_m;
          if (l == 1 && std::sin(t) > 0)
            r += bulge_m;
          const Eigen::Vector3d axis = k.axis_rest();
          const Eigen::Vector3d p = k.joint_rest_m + h * axis +
                                    r * (std::cos(t) * Eigen::Vector3d::UnitZ() +
                                         std::sin(t) * axis.cross(Eigen::Vector3d::UnitZ()));
          c.push_back(p.cast<float>(),
                      {std::uint8_t(40 + 150 * h / len), std::uint8_t(128 + 100 * std::cos(t)),
                       std::uint8_t(l ? 200 : 60)});
        }
    }
    return c;
  }
  static ti::core::PointCloud move(const ti::core::PointCloud& rest,
                                   const std::vector<Eigen::Isometry3d>& t,
                                   std::size_t trunk_points) {
    ti::core::PointCloud c = rest;
    for (std::size_t i = 0; i < c.size(); ++i)
      c.set_position(i,
                     (t[i < trunk_points ? 0 : 1] * rest.position(i).cast<double>()).cast<float>());
    return c;
  }
  std::size_t trunk_points(double spacing = 0.006) const {
    const ti::core::Link& k = skeleton.links[0];
    return std::size_t(int(k.length_m() / spacing)) *
           std::size_t(int(2 * M_PI * k.radius_m / spacing));
  }
};

// The rest pose moved a little, the trunk turned by 0.3 `angle` about the vertical and the arm
// raised by `angle` (radians).
inline ti::core::Pose moved_pose(const ti::core::Skeleton& s, double angle) {
  ti::core::Pose p = ti::core::Pose::rest(s);
  p.root_position_m += Eigen::Vector3d(0.05, 0, 0.02);
  p.local_rotations[0] =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * angle, Eigen::Vector3d::UnitY()));
  p.local_rotations[1] = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  return p;
}

}  // namespace ti::test
