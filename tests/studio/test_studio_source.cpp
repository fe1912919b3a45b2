// lib/studio for a studio source (tistudiosrc): what it loads at start (source_files.h), which
// frame it renders for each output and moment, and which of the frame's images form the output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "core/chess_board.h"
#include "core/error.h"
#include "io/rig_file.h"
#include "studio/source_files.h"
#include "studio/studio.h"

using namespace ti::studio;
namespace fs = std::filesystem;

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

// The part and message of the SourceError that loading throws.
struct Failure {
  std::optional<SourcePart> part;
  std::string message;
};
Failure failure_of(const StudioSettings& settings, const SourceFiles& files) {
  try {
    load_source_start(settings, files);
  } catch (const SourceError& e) {
    return {e.part(), e.what()};
  }
  return {};
}

SourceFiles files(const std::string& rig, const std::string& calibration = "",
                  const std::string& board = "", StudioOutput output = StudioOutput::kCluster) {
  return {rig, calibration, board, output};
}

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() /
         ("ti-studio-source-" + std::to_string(::getpid()) + "-" + name);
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

TEST(StudioSource, StartsWithWhatItIsGiven) {
  StudioSettings settings;
  settings.cluster = 4;
  SourceStart start = load_source_start(settings, {});
  EXPECT_FALSE(start.rig);
  EXPECT_FALSE(start.calibration);
  EXPECT_FALSE(start.board);
  ASSERT_TRUE(start.performance.motion);
  EXPECT_EQ(start.performance.description, "procedural tai-chi form");
  // A rig file that does not exist yet is not used (the source writes it later).
  const fs::path rig = temp_path("rig.yaml");
  fs::remove(rig);
  EXPECT_FALSE(load_source_start(settings, files(rig.string())).rig);
  ti::io::save_rig(make_studio_rig({.width = 80, .height = 60}), rig);
  start = load_source_start(
      settings, files(rig.string(), rig.string(), "9x6@0.08+0.04", StudioOutput::kColour));
  ASSERT_TRUE(start.rig);
  EXPECT_EQ(start.rig->find(4)->cameras[0].width, 80);
  ASSERT_TRUE(start.calibration);
  ASSERT_TRUE(start.board);
  EXPECT_EQ(start.board->to_string(), "9x6@0.08+0.04");
  fs::remove(rig);
}

TEST(StudioSource, AFailedStartSaysWhichPartFailed) {
  const fs::path broken = temp_path("broken.yaml");
  std::ofstream(broken) << "clusters: [{\n";
  const std::string missing = temp_path("missing.yaml").string();
  const StudioSettings settings;
  Failure f = failure_of(settings, files(broken.string(), missing));
  EXPECT_EQ(f.part, SourcePart::kRig);  // the first part that fails
  EXPECT_EQ(f.message.rfind("Cannot use the rig file: ", 0), 0u) << f.message;
  f = failure_of(settings, files("", missing));
  EXPECT_EQ(f.part, SourcePart::kCalibration);
  EXPECT_EQ(f.message.rfind("Cannot use the calibration file: ", 0), 0u) << f.message;
  f = failure_of(settings, files("", "", "9x6"));
  EXPECT_EQ(f.part, SourcePart::kBoard);
  EXPECT_EQ(f.message.rfind("Cannot show the board: ", 0), 0u) << f.message;
  f = failure_of(settings, files("", "", "9x6@0.08", StudioOutput::kRgbd));
  EXPECT_EQ(f.part, SourcePart::kBoard);
  EXPECT_EQ(f.message,
            "Cannot show the board: a board capture has no ground-truth output: use "
            "output=cluster or output=colour");
  StudioSettings body = settings;
  body.body = "/nonexistent/body";
  f = failure_of(body, {});
  EXPECT_EQ(f.part, SourcePart::kBody);
  EXPECT_EQ(f.message.rfind("Cannot use the body: body '/nonexistent/body'", 0), 0u) << f.message;
  StudioSettings motion = settings;
  motion.motion_path = "/nonexistent/walk.bvh";
  f = failure_of(motion, {});
  EXPECT_EQ(f.part, SourcePart::kMotion);
  EXPECT_EQ(f.message.rfind("Cannot use the motion file: ", 0), 0u) << f.message;
  fs::remove(broken);
}
