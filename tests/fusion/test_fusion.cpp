#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/error.h"
#include "fusion/fusion.h"
#include "fusion/voxel_merge.h"
#include "metrics/surface_distance.h"
#include "studio_views.h"

namespace {

using ti::fusion::Fuser;
using ti::fusion::FusionSettings;
using ti::fusion::FusionStats;

TEST(FusionStudio, GroundTruthExplore) {
  ti::test::StudioViews studio;
  for (double t : {2.0, 9.0}) {
    auto f = studio.truth(t, 1);
    const auto surface = studio.surface(f.posed);
    for (double voxel : {0.0, 0.003, 0.004, 0.005, 0.006, 0.008, 0.01}) {
      FusionSettings s;
      s.voxel_m = voxel;
      Fuser fuser(s);
      ti::core::PointCloud cloud;
      FusionStats st;
      const auto views = studio.views(f.truth);
      fuser.fuse(views, cloud, &st);
      std::vector<double> d;
      for (std::size_t i = 0; i < cloud.size(); ++i)
        d.push_back(surface.distance(cloud.position(i)));
      const auto sum = ti::metrics::summarise_distances(d);
      std::printf(
          "t %.0f voxel %.3f: depth px %zu points %zu median %.2f mm p95 %.2f max %.2f "
          "above1cm %zu  bp %.2f ms merge %.2f ms\n",
          t, voxel, st.depth_pixels, st.points, sum.median_m * 1e3, sum.p95_m * 1e3,
          sum.max_m * 1e3, sum.above_1cm, st.back_projection_ms, st.merge_ms);
    }
  }
}

}  // namespace
