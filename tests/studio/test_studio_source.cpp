// lib/studio for a studio source (tistudiosrc): which frame it renders for each output and
// moment, and which of the frame's images form the output.
#include <gtest/gtest.h>

#include <string>

#include "core/chess_board.h"
#include "core/error.h"
#include "studio/studio.h"

using namespace ti::studio;

namespace {

// A small studio, built once: construction ray-traces the room for each camera.
Studio& small_studio() {
  static Studio studio = [] {
    StudioSettings settings;
    settings.cluster = 2;
    return Studio(settings, make_studio_rig({.width = 64, .height = 48}));
  }();
  return studio;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         (a.empty() || cv::norm(a, b, cv::NORM_INF) == 0);
}

bool same_images(const ClusterImages& a, const ClusterImages& b) {
  return same(a.gray[0], b.gray[0]) && same(a.gray[1], b.gray[1]) && same(a.gray[2], b.gray[2]) &&
         same(a.colour, b.colour);
}

}  // namespace

TEST(StudioSource, EachOutputAndMomentRendersItsFrame) {
  Studio& studio = small_studio();
  const SourceTime empty{.t_s = 0.4, .performance_s = 0, .empty = true};
  const SourceTime on{.t_s = 1.4, .performance_s = 1.0, .empty = false};
  const std::uint64_t key = 1400000000;
  // Before the performance: the empty studio (its ground truth for rgbd), no pose.
  StudioFrame f = studio.render_output(StudioOutput::kCluster, empty, key);
  EXPECT_TRUE(same_images(f.images, studio.render_empty(0.4, key).images));
  EXPECT_TRUE(f.posed.positions.empty());
  f = studio.render_output(StudioOutput::kRgbd, empty, key);
  EXPECT_EQ(f.truth.valid_pixels(), 0);
  EXPECT_TRUE(same(f.truth.colour, studio.render_empty_truth(0.4).truth.colour));
  // Then the performer at the performance's time.
  f = studio.render_output(StudioOutput::kCluster, on, key);
  const StudioFrame direct = studio.render(1.0, key, StudioOutput::kCluster);
  EXPECT_TRUE(same_images(f.images, direct.images));
  EXPECT_EQ(f.posed.t_s, 1.0);
  EXPECT_FALSE(f.posed.positions.empty());
  f = studio.render_output(StudioOutput::kRgbd, on, key);
  EXPECT_GT(f.truth.valid_pixels(), 0);
  EXPECT_TRUE(same(f.truth.depth_mm, studio.render(1.0, key, StudioOutput::kRgbd).truth.depth_mm));
  // Or the board instead of the performer, which has no ground truth.
  const ti::core::ChessBoard board = ti::core::parse_chess_board("9x6@0.08+0.04");
  f = studio.render_output(StudioOutput::kColour, on, key, &board);
  EXPECT_TRUE(same(f.images.colour, studio.render_board(1.0, key, board).images.colour));
  EXPECT_TRUE(f.posed.positions.empty());
  EXPECT_THROW(studio.render_output(StudioOutput::kRgbd, on, key, &board), ti::core::Error);
}

TEST(StudioSource, ThePerformersFrameCarriesItsLitColours) {
  Studio& studio = small_studio();
  const StudioFrame f = studio.render(1.0, 1, StudioOutput::kColour);
  const LitBody lit = light_body(studio.performer().body(), f.posed, Lighting::studio());
  EXPECT_EQ(f.lit.rgb.size(), studio.performer().body().rest_positions.size());
  EXPECT_EQ(f.lit.rgb, lit.rgb);
}

TEST(StudioSource, EachOutputsPlanesInOrder) {
  StudioFrame f;
  const auto& g = f.images.gray;
  EXPECT_EQ(output_planes(f, StudioOutput::kCluster),
            (std::vector<const cv::Mat*>{&g[0], &g[1], &g[2], &f.images.colour}));
  EXPECT_EQ(output_planes(f, StudioOutput::kRgbd),
            (std::vector<const cv::Mat*>{&f.truth.depth_mm, &f.truth.colour}));
  EXPECT_EQ(output_planes(f, StudioOutput::kColour),
            (std::vector<const cv::Mat*>{&f.images.colour}));
}
