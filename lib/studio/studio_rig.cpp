#include "studio_rig.h"

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "io/rig_file.h"

namespace ti::studio {

namespace {

// A deterministic number in [-1, 1] for (cluster, role, what).
double jitter(int cluster, int role, int what) {
  std::uint32_t h = std::uint32_t(cluster) * 73856093u ^ std::uint32_t(role + 1) * 19349663u ^
                    std::uint32_t(what + 7) * 83492791u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return (h % 20001) / 10000.0 - 1.0;
}

}  // namespace

core::Rig make_studio_rig(const StudioRigOptions& o) {
  if (o.width < 16 || o.height < 16 || o.width > 4096 || o.height > 4096)
    throw core::Error("studio rig: image size " + std::to_string(o.width) + "x" +
                      std::to_string(o.height) + " is outside 16..4096");
  if (o.clusters < 1 || o.clusters > 255)
    throw core::Error("studio rig: cluster count must be 1..255");
  core::Rig rig;
  for (int i = 0; i < o.clusters; ++i) {
    const double azimuth = 2 * std::numbers::pi * i / o.clusters;
    const bool high = i % 2 == 1;
    const Eigen::Vector3d centre(o.radius_m * std::sin(azimuth), high ? 2.2 : 1.2,
                                 o.radius_m * std::cos(azimuth));
    const Eigen::Vector3d target(0, high ? 1.2 : 0.9, 0);
    const Eigen::Vector3d z = (target - centre).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = y;
    r.col(2) = z;
    const double focal_mm = high ? 6.0 : 3.8;
    core::Cluster c;
    c.id = i;
    for (core::CameraRole role : core::kCameraRoles) {
      const int ri = static_cast<int>(role);
      core::Camera& cam = c.camera(role);
      cam.width = o.width;
      cam.height = o.height;
      const double f = focal_mm * o.width / 4.8 * (1 + 0.008 * jitter(i, ri, 0));
      cam.intrinsics = {f, f * (1 + 0.002 * jitter(i, ri, 1)),
                        (o.width - 1) / 2.0 + 0.01 * o.width * jitter(i, ri, 2),
                        (o.height - 1) / 2.0 + 0.01 * o.height * jitter(i, ri, 3)};
      cam.distortion.k1 = (high ? -0.06 : -0.14) * (1 + 0.1 * jitter(i, ri, 4));
      cam.distortion.k2 = high ? 0.01 : 0.035;
      cam.distortion.p1 = 0.0004 * jitter(i, ri, 5);
      cam.distortion.p2 = 0.0004 * jitter(i, ri, 6);
      Eigen::Vector3d offset = Eigen::Vector3d::Zero();
      if (role == core::CameraRole::kSecond)
        offset = kHorizontalBaselineM * x;
      if (role == core::CameraRole::kThird)
        offset = kVerticalBaselineM * y;
      if (role == core::CameraRole::kColour)
        offset = -kColourOffsetM * x;
      const double deg = std::numbers::pi / 180;
      const Eigen::Matrix3d mount =
          (Eigen::AngleAxisd(0.3 * deg * jitter(i, ri, 7), Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(0.3 * deg * jitter(i, ri, 8), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(0.3 * deg * jitter(i, ri, 9), Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
      cam.extrinsics.rotation = r * mount;
      cam.extrinsics.translation_m = centre + offset;
    }
    rig.clusters.push_back(c);
  }
  io::validate_rig(rig, "studio rig");
  rig.workspace = core::Workspace{kWorkspaceMin, kWorkspaceMax};
  return rig;
}

}  // namespace ti::studio
