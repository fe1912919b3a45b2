// tifuse's default fusion settings for the studio (4 mm voxels, the studio's workspace as the
// crop box), for the tests and benchmarks that fuse studio clusters the way the element does.
#pragma once

#include "fusion/fusion.h"

namespace ti::test {

inline fusion::FusionSettings studio_fusion_settings(double voxel_m = 0.004) {
  fusion::FusionSettings s;
  s.voxel_m = voxel_m;
  s.crop = fusion::CropBox{{-1, 0, -1}, {1, 2.5f, 1}};
  return s;
}

}  // namespace ti::test
