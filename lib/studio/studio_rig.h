// The virtual rig: 12 camera clusters evenly spaced around the studio's workspace.
//
// Geometry (docs/studio.md has a drawing):
// - The workspace is the box x, z in [-1, 1] m, y in [0, 2.5] m; its centre (0, 1.25, 0).
// - Cluster i stands at azimuth 30 i degrees on a circle of radius 2 m (inside a 4 x 4 m frame).
//   Even clusters hang at 1.2 m with 3.8 mm lenses and see the whole body; odd clusters hang at
//   2.2 m with 6 mm lenses and look down at the upper body.
// - In each cluster the reference camera is the corner of an L: the second camera sits 12 cm to
//   its right (horizontal baseline, +x of the reference camera) and the third 12 cm below it
//   (vertical baseline, +y), and the colour camera 6 cm to its left. Each camera has its own small
//   mounting error (a few tenths of a degree) and intrinsics that differ by up to 1 %, as real
//   ones do, so that rectification has work to do.
// - 1/3-inch sensors (4.8 x 3.6 mm): fx = f * width / 4.8 mm; mild barrel distortion.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/rig.h"

namespace ti::studio {

struct StudioRigOptions {
  int width = 320, height = 240;
  int clusters = 12;
  double radius_m = 2.0;
};

inline const Eigen::Vector3d kWorkspaceCentre(0, 1.25, 0);
inline const Eigen::Vector3d kWorkspaceMin(-1, 0, -1);
inline const Eigen::Vector3d kWorkspaceMax(1, 2.5, 1);
inline constexpr double kHorizontalBaselineM = 0.12;
inline constexpr double kVerticalBaselineM = 0.12;
inline constexpr double kColourOffsetM = 0.06;

core::Rig make_studio_rig(const StudioRigOptions& options = {});

}  // namespace ti::studio
