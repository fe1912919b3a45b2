#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <random>
#include <tuple>

#include "common/studio_views.h"
#include "core/error.h"
#include "fusion/fusion.h"
#include "skeleton/segmentation.h"
#include "studio/performer_skeleton.h"

namespace {

using ti::skeleton::segment_points;

// Two links by hand: a thick vertical torso and a thin arm along +x from its side.
ti::core::Skeleton two_links() {
  ti::core::Skeleton s;
  s.links.push_back({"torso", -1, {0, 1, 0}, {0, 1.5, 0}, 0.15});
  s.links.push_back({"arm", 0, {0.15, 1.45, 0}, {0.7, 1.45, 0}, 0.04});
  return s;
}

TEST(Segmentation, NearestCylinderSurfaceWithinTheRadius) {
  const ti::core::Skeleton s = two_links();
  const auto transforms = ti::core::forward_kinematics(s, ti::core::Pose::rest(s));
  ti::core::PointCloud cloud;
  cloud.push_back({0, 1.2f, 0.15f}, {});      // on the torso's surface
  cloud.push_back({0.4f, 1.49f, 0}, {});      // on the arm's surface
  cloud.push_back({0.16f, 1.45f, 0.0f}, {});  // 1 cm outside the torso, 1 cm inside the arm
  cloud.push_back({0, 1.2f, 0.30f}, {});      // 15 cm off the torso: more than 0.5 r + 3 cm
  cloud.push_back({0, 1.2f, 0.22f}, {});      // 7 cm off: within 0.5 x 0.15 + 0.03
  cloud.push_back({2, 2, 2}, {});             // clutter
  const auto seg = segment_points(cloud, s, transforms);
  EXPECT_EQ(seg.link, (std::vector<int>{0, 1, 1, -1, 0, -1}));
  EXPECT_NEAR(seg.outside_m[0], 0.0, 1e-6);
  EXPECT_NEAR(seg.outside_m[2], -0.01, 1e-6);
  EXPECT_EQ(seg.counts, (std::vector<std::size_t>{2, 2}));
  EXPECT_EQ(seg.unexplained, 2u);

  // Moved: the arm rotated 90 degrees about its joint (pointing down); the models are the rest
  // positions of the points, wherever the arm is.
  ti::core::Pose pose = ti::core::Pose::rest(s);
  pose.local_rotations[1] = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ());
  const auto moved = ti::core::forward_kinematics(s, pose);
  ti::core::PointCloud arm;
  arm.push_back((moved[1] * Eigen::Vector3d(0.4, 1.49, 0)).cast<float>(), {9, 8, 7});
  const auto arm_seg = segment_points(arm, s, moved);
  ASSERT_EQ(arm_seg.link, (std::vector<int>{1}));
  const auto models = ti::skeleton::link_models(arm, arm_seg, moved);
  ASSERT_EQ(models[1].rest_points.size(), 1u);
  EXPECT_LT((models[1].rest_points[0] - Eigen::Vector3f(0.4f, 1.49f, 0)).norm(), 1e-6);
  EXPECT_EQ(models[1].colours[0], (ti::core::Rgb8{9, 8, 7}));
  EXPECT_TRUE(models[0].rest_points.empty());

  EXPECT_THROW(segment_points(cloud, s, {transforms[0]}), ti::core::Error);
}

// On the studio: the fused ground-truth cloud segmented with the true pose agrees with the
// body's skinning (each point's nearest vertex and the link that moves that vertex most). The
// tunic is left out of the comparison: it hangs from the hips over the thighs, so the skinning
// gives it to the pelvis where the cylinders see thighs, and its flare lies outside every
// cylinder (points the skeleton does not model).
TEST(Segmentation, TheStudioPerformerAgreesWithItsSkinning) {
  ti::test::StudioViews studio;
  ti::fusion::FusionSettings fs;
  fs.crop = ti::fusion::CropBox{{-1, 0, -1}, {1, 2.5f, 1}};
  ti::fusion::Fuser fuser(fs);
  const ti::studio::BodyMesh& body = studio.studios[0]->performer().body();
  const ti::core::Skeleton& skeleton = studio.studios[0]->performer().skeleton();
  for (double t : {3.0, 12.0}) {
    const auto f = studio.truth(t, 1);
    ti::core::PointCloud cloud;
    fuser.fuse(studio.views(f.truth), cloud);
    const auto seg = segment_points(cloud, skeleton, f.posed.link_transforms);
    // Nearest posed vertex by a 1 cm grid.
    std::map<std::tuple<int, int, int>, std::vector<int>> grid;
    auto cell = [](const Eigen::Vector3f& p) {
      return std::make_tuple(int(std::floor(p.x() / 0.01f)), int(std::floor(p.y() / 0.01f)),
                             int(std::floor(p.z() / 0.01f)));
    };
    for (int v = 0; v < int(f.posed.positions.size()); ++v)
      grid[cell(f.posed.positions[v])].push_back(v);
    std::size_t agree = 0, compared = 0, tunic = 0, unexplained_body = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto [cx, cy, cz] = cell(cloud.position(i));
      int nearest = -1;
      float best = 1e9f;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find({cx + dx, cy + dy, cz + dz});
            if (it == grid.end())
              continue;
            for (const int v : it->second) {
              const float d = (f.posed.positions[v] - cloud.position(i)).squaredNorm();
              if (d < best) {
                best = d;
                nearest = v;
              }
            }
          }
      if (nearest < 0)
        continue;
      if (body.material[nearest] == ti::studio::Material::kTunic) {
        ++tunic;
        continue;
      }
      unexplained_body += seg.link[i] < 0;
      const auto& w = body.weights[nearest];
      const int dominant =
          body.weight_links[nearest][std::max_element(w.begin(), w.end()) - w.begin()];
      ++compared;
      agree += seg.link[i] == dominant;
    }
    const double agreement = double(agree) / double(compared);
    const double unexplained = double(unexplained_body) / double(compared);
    std::printf(
        "t %.0f s: %zu points (%zu on the tunic, left out), %.1f %% of the others agree "
        "with the skinning, %.2f %% of them unexplained; %.1f %% of all unexplained\n",
        t, cloud.size(), tunic, 100 * agreement, 100 * unexplained,
        100.0 * double(seg.unexplained) / double(cloud.size()));
    EXPECT_GT(compared, cloud.size() / 2);
    EXPECT_GT(agreement, 0.92);
    EXPECT_LT(unexplained, 0.02);
  }
}

}  // namespace

namespace {

TEST(Segmentation, CylinderDistanceByHand) {
  using ti::skeleton::cylinder_outside;
  const Eigen::Vector3d a(0, 0, 0), b(0, 1, 0);
  EXPECT_DOUBLE_EQ(cylinder_outside({0.5, 0.5, 0}, a, b, 0.2), 0.3);    // beside the wall
  EXPECT_DOUBLE_EQ(cylinder_outside({0.1, 0.5, 0}, a, b, 0.2), -0.1);   // inside, near wall
  EXPECT_DOUBLE_EQ(cylinder_outside({0, 0.05, 0}, a, b, 0.2), -0.05);   // inside, near end
  EXPECT_DOUBLE_EQ(cylinder_outside({0.1, 1.3, 0}, a, b, 0.2), 0.3);    // above the end face
  EXPECT_NEAR(cylinder_outside({0.5, 1.4, 0}, a, b, 0.2), 0.5, 1e-15);  // beyond the rim
  EXPECT_DOUBLE_EQ(ti::skeleton::segment_distance({0.5, 1.4, 0}, a, b), std::hypot(0.5, 0.4));
}

}  // namespace

// The grid of candidate links must not change the answer: every point gets the link whose
// cylinder surface is nearest of all (a brute-force search), in a posed studio skeleton, with
// points spread over and far around it.
TEST(Segmentation, CandidateGridGivesTheNearestLink) {
  const ti::core::Skeleton skeleton = ti::studio::performer_skeleton();
  ti::core::Pose pose = ti::core::Pose::rest(skeleton);
  pose.local_rotations[std::size_t(skeleton.find("upper_arm_l"))] =
      Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  const auto transforms = ti::core::forward_kinematics(skeleton, pose);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> x(-1.2f, 1.2f), y(-0.3f, 2.3f);
  ti::core::PointCloud cloud;
  for (int i = 0; i < 20000; ++i)
    cloud.push_back({x(rng), y(rng), x(rng)}, {});
  const ti::skeleton::SegmentationOptions options{2.0, 0.5};  // allow far points too
  const auto seg = segment_points(cloud, skeleton, transforms, options);
  std::size_t explained = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    int best = -1;
    double best_outside = 1e9;
    for (int l = 0; l < skeleton.size(); ++l) {
      const auto& link = skeleton.links[std::size_t(l)];
      const double d = ti::skeleton::cylinder_outside(
          cloud.position(i).cast<double>(), transforms[std::size_t(l)] * link.joint_rest_m,
          transforms[std::size_t(l)] * link.tip_rest_m, link.radius_m);
      if (d < best_outside) {
        best_outside = d;
        best = l;
      }
    }
    const auto& link = skeleton.links[std::size_t(best)];
    const int want = best_outside <= 2.0 * link.radius_m + 0.5 ? best : -1;
    ASSERT_EQ(seg.link[i], want) << "point " << i;
    explained += want >= 0;
  }
  EXPECT_GT(explained, cloud.size() / 4);
  EXPECT_LT(explained, cloud.size());
}
