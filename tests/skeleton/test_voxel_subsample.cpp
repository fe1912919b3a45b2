// Cluster Q (lib/skeleton/voxel_subsample.h): one mean point per occupied voxel, whatever the
// order of the input, and every input point sent to its voxel.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/error.h"
#include "skeleton/voxel_subsample.h"

namespace {

using ti::skeleton::VoxelSubsampler;

// Points on a 1 cm lattice over 20 x 10 x 5 cm, three per lattice node (jittered within 2 mm),
// listed node by node: in voxel order, as a fused cloud comes.
std::vector<float> lattice() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> jitter(0.001f, 0.003f);
  std::vector<float> xyz;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 20; ++x)
        for (int k = 0; k < 3; ++k)
          for (float c : {0.01f * float(x), 0.01f * float(y) - 0.05f, 0.01f * float(z)})
            xyz.push_back(c + jitter(rng));
  return xyz;
}

// The voxel index of a point, computed directly.
std::array<int, 3> cell(const float* p, double voxel_m) {
  return {int(std::floor(p[0] / voxel_m)), int(std::floor(p[1] / voxel_m)),
          int(std::floor(p[2] / voxel_m))};
}

// Every point's representative is the mean of the points of its voxel, and counts add up.
void expect_means(const VoxelSubsampler& s, const std::vector<float>& xyz, double voxel_m) {
  const std::size_t n = xyz.size() / 3;
  ASSERT_EQ(s.voxel_of_point().size(), n);
  std::vector<Eigen::Vector3d> sum(s.points().size(), Eigen::Vector3d::Zero());
  std::vector<int> count(s.points().size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t v = s.voxel_of_point()[i];
    ASSERT_LT(v, s.points().size());
    sum[v] += Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    ++count[v];
    // Points sharing a representative share a voxel.
    for (std::size_t j : {std::size_t(0), n / 2})
      if (s.voxel_of_point()[j] == v) {
        EXPECT_EQ(cell(&xyz[3 * i], voxel_m), cell(&xyz[3 * j], voxel_m));
      }
  }
  for (std::size_t v = 0; v < s.points().size(); ++v) {
    EXPECT_EQ(float(count[v]), s.counts()[v]);
    EXPECT_LT((sum[v] / count[v] - s.points()[v].cast<double>()).norm(), 1e-6);
  }
}

TEST(VoxelSubsample, OneMeanPerVoxelInVoxelOrder) {
  const std::vector<float> xyz = lattice();
  VoxelSubsampler s;
  s.run(xyz, 0.025);
  // 20 x 10 x 5 cm on 2.5 cm voxels, the y range straddling 0: 8 x 5 (or 4) x 2 voxels.
  EXPECT_GE(s.points().size(), 8u * 4 * 2);
  EXPECT_LE(s.points().size(), 9u * 5 * 3);
  expect_means(s, xyz, 0.025);
}

TEST(VoxelSubsample, TheOrderOfThePointsChangesNothingButTheOrderOfTheVoxels) {
  const std::vector<float> xyz = lattice();
  VoxelSubsampler sorted;
  sorted.run(xyz, 0.025);
  std::vector<std::size_t> order(xyz.size() / 3);
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(11));
  std::vector<float> shuffled;
  for (std::size_t i : order)
    shuffled.insert(shuffled.end(), xyz.begin() + std::ptrdiff_t(3 * i),
                    xyz.begin() + std::ptrdiff_t(3 * i + 3));
  VoxelSubsampler s;
  s.run(shuffled, 0.025);
  ASSERT_EQ(s.points().size(), sorted.points().size());
  expect_means(s, shuffled, 0.025);
  // The same voxels, each with the same count.
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t a = sorted.voxel_of_point()[order[k]], b = s.voxel_of_point()[k];
    EXPECT_EQ(sorted.counts()[a], s.counts()[b]);
    EXPECT_LT((sorted.points()[a] - s.points()[b]).norm(), 1e-6f);
  }
}

TEST(VoxelSubsample, ReusedForAnotherCloudForgetsTheFirst) {
  VoxelSubsampler s;
  s.run(lattice(), 0.025);
  const std::vector<float> two = {0.001f, 0.001f, 0.001f, 0.5f, 0.5f, 0.5f, 0.002f, 0.002f, 0.002f};
  s.run(two, 0.025);
  ASSERT_EQ(s.points().size(), 2u);
  EXPECT_EQ(s.counts()[0], 2.0f);
  EXPECT_EQ(s.counts()[1], 1.0f);
  EXPECT_EQ(s.voxel_of_point(), (std::vector<std::uint32_t>{0, 1, 0}));
  expect_means(s, two, 0.025);
}

TEST(VoxelSubsample, PointsThatAreNotFiniteHaveNoVoxel) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> xyz = {0.001f, 0.001f, 0.001f, nan, 0,   0,
                                  0.002f, 0.002f, 0.002f, 0,   inf, 0};
  VoxelSubsampler s;
  s.run(xyz, 0.025);
  ASSERT_EQ(s.points().size(), 1u);
  EXPECT_EQ(s.counts()[0], 2.0f);
  EXPECT_EQ(s.voxel_of_point(),
            (std::vector<std::uint32_t>{0, VoxelSubsampler::kNone, 0, VoxelSubsampler::kNone}));
}

TEST(VoxelSubsample, AVoxelThatIsNotPositiveIsAnError) {
  VoxelSubsampler s;
  EXPECT_THROW(s.run(lattice(), 0), ti::core::Error);
  EXPECT_THROW(s.run(lattice(), -0.01), ti::core::Error);
}

}  // namespace
