// Rig calibration (lib/calibration): the chessboard, its detection and ordering, the camera
// model's derivatives, the bundle adjustment, the capture folder, and a whole calibration of a
// small studio rig compared with the rig it was rendered with.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numbers>
#include <random>

#include "calibration/board_capture.h"
#include "calibration/board_detection.h"
#include "calibration/bundle_adjustment.h"
#include "calibration/projection.h"
#include "calibration/rig_calibration.h"
#include "calibration/rig_comparison.h"
#include "core/chess_board.h"
#include "core/error.h"
#include "studio/board_renderer.h"
#include "studio/cluster_renderer.h"
#include "studio/room.h"
#include "studio/studio_rig.h"

namespace {

using ti::core::CameraRole;
using ti::core::ChessBoard;
namespace fs = std::filesystem;

TEST(ChessBoard, CornersAndColours) {
  const ChessBoard b;  // 9 x 6 squares of 8 cm
  const auto c = b.corners();
  ASSERT_EQ(int(c.size()), 8 * 5);
  EXPECT_NEAR(c[0].x(), -0.36 + 0.08, 1e-12);
  EXPECT_NEAR(c[0].y(), -0.24 + 0.08, 1e-12);
  EXPECT_NEAR(c[1].x() - c[0].x(), 0.08, 1e-12);   // along a row
  EXPECT_NEAR(c[8].y() - c[0].y(), 0.08, 1e-12);   // next row
  EXPECT_EQ(b.colour_at(-0.35, -0.23), 0);         // top-left square black
  EXPECT_EQ(b.colour_at(0.35, 0.23), 1);           // bottom-right white (counts differ in parity)
  EXPECT_EQ(b.colour_at(-0.35 + 0.08, -0.23), 1);  // its neighbour
  EXPECT_EQ(b.colour_at(0.38, 0), 1);              // margin
  EXPECT_EQ(b.colour_at(0.41, 0), -1);             // off the board
}

TEST(ChessBoard, ParsesAndRefuses) {
  const ChessBoard b = ti::core::parse_chess_board("10x7@0.1+0.05");
  EXPECT_EQ(b.squares_x, 10);
  EXPECT_EQ(b.squares_y, 7);
  EXPECT_DOUBLE_EQ(b.square_m, 0.1);
  EXPECT_DOUBLE_EQ(b.margin_m, 0.05);
  EXPECT_DOUBLE_EQ(ti::core::parse_chess_board("9x6@0.08").margin_m, ChessBoard{}.margin_m);
  for (const char* bad : {"9x6", "9x6@", "9x6@-1", "ax6@0.1", "9x6@0.1+", "9x6@0.1x"})
    EXPECT_THROW(ti::core::parse_chess_board(bad), ti::core::Error) << bad;
  try {
    ti::core::parse_chess_board("8x6@0.1");
    FAIL();
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("one square count must be odd"), std::string::npos);
  }
}

TEST(Projection, DerivativesMatchDifferences) {
  ti::calibration::LensParameters lens;
  lens << 253, 251, 161, 118, -0.14, 0.035, 4e-4, -3e-4;
  const Eigen::Vector3d x(0.3, -0.2, 1.7);
  ti::calibration::ProjectionJacobian j;
  ti::calibration::project_point(lens, x, &j);
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d a = x, b = x;
    a[k] += 1e-6;
    b[k] -= 1e-6;
    const Eigen::Vector2d d =
        (ti::calibration::project_point(lens, a) - ti::calibration::project_point(lens, b)) / 2e-6;
    EXPECT_NEAR((d - j.point.col(k)).norm(), 0, 1e-4 * (1 + d.norm())) << k;
  }
  for (int k = 0; k < 8; ++k) {
    auto a = lens, b = lens;
    const double h = 1e-6 * std::max(1.0, std::abs(lens[k]));
    a[k] += h;
    b[k] -= h;
    const Eigen::Vector2d d =
        (ti::calibration::project_point(a, x) - ti::calibration::project_point(b, x)) / (2 * h);
    EXPECT_NEAR((d - j.lens.col(k)).norm(), 0, 1e-4 * (1 + d.norm())) << k;
  }
}

// A frontal board in front of the studio's cluster 0 reference camera, rolled in its own plane:
// found whatever the roll, in the board's own order, close to the true corners.
TEST(Detection, FindsTheBoardInItsOwnOrder) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  const ti::core::Cluster& cluster = rig.clusters[0];
  const ti::core::Camera& cam = cluster.camera(CameraRole::kReference);
  ti::studio::ClusterRenderer renderer(cluster, ti::studio::Lighting::studio(), 7);
  const ChessBoard board;
  for (double roll_deg : {0.0, 90.0, 180.0, -135.0, 20.0}) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    // Facing the camera 1.6 m in front of it, rolled about the viewing axis.
    pose.linear() = cam.extrinsics.rotation *
                    Eigen::AngleAxisd(roll_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ())
                        .toRotationMatrix();
    pose.translation() = cam.camera_to_world(Eigen::Vector3d(0.05, 0.02, 1.6));
    const auto images = renderer.render_board(board, pose, 1.0, 11, false);
    const auto found = ti::calibration::detect_chess_board(images.gray[0], board);
    ASSERT_TRUE(found) << roll_deg;
    const auto corners = board.corners();
    double worst = 0;
    for (std::size_t k = 0; k < corners.size(); ++k)
      worst = std::max(worst, ((*found)[k] - *cam.project(pose * corners[k])).norm());
    EXPECT_LT(worst, 0.5) << "roll " << roll_deg;
    // The colour camera too (RGB input).
    EXPECT_TRUE(ti::calibration::detect_chess_board(images.colour, board)) << roll_deg;
  }
  // The back of the board is plain: nothing found.
  Eigen::Isometry3d back = Eigen::Isometry3d::Identity();
  back.linear() = cam.extrinsics.rotation *
                  Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  back.translation() = cam.camera_to_world(Eigen::Vector3d(0, 0, 1.6));
  EXPECT_FALSE(ti::calibration::detect_chess_board(
      renderer.render_board(board, back, 1.0, 12, false).gray[0], board));
}

// Exact observations of a perturbed start: the adjustment returns to the truth.
TEST(BundleAdjustment, RecoversCamerasFromExactViews) {
  using namespace ti::calibration;
  const ti::core::Rig rig = ti::studio::make_studio_rig({.clusters = 4});
  const ChessBoard board;
  BundleProblem truth;
  truth.points = board.corners();
  for (const auto& cl : rig.clusters)
    for (const auto& cam : cl.cameras) {
      const Eigen::Matrix3d r = cam.extrinsics.rotation.transpose();
      truth.cameras.push_back({r, -(r * cam.extrinsics.translation_m), lens_parameters(cam)});
    }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int b = 0; b < 40; ++b) {
    const double a = 2 * std::numbers::pi * b / 40;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
    truth.boards.push_back(
        {r, Eigen::Vector3d(0.3 * u(rng), 1.0 + 0.2 * u(rng), 0.3 * u(rng)), b == 0});
  }
  for (std::size_t c = 0; c < truth.cameras.size(); ++c)
    for (std::size_t b = 0; b < truth.boards.size(); ++b) {
      BoardView v{int(c), int(b), {}};
      bool ok = true;
      for (const auto& p : truth.points) {
        const Eigen::Vector3d xc = truth.cameras[c].world_to_camera *
                                       (truth.boards[b].board_to_world * p + truth.boards[b].t) +
                                   truth.cameras[c].t;
        if (xc.z() < 0.5) {
          ok = false;
          break;
        }
        const Eigen::Vector2d px = project_point(truth.cameras[c].lens, xc);
        if (px.x() < 0 || px.y() < 0 || px.x() > 319 || px.y() > 239)
          ok = false;
        v.pixels.push_back(px);
      }
      // Only the board's front is seen.
      const Eigen::Vector3d normal = truth.boards[b].board_to_world.col(2);
      const Eigen::Vector3d centre =
          -(truth.cameras[c].world_to_camera.transpose() * truth.cameras[c].t);
      if (ok && normal.dot(truth.boards[b].t - centre) > 0)
        truth.views.push_back(std::move(v));
    }
  ASSERT_GT(truth.views.size(), 60u);
  BundleProblem start = truth;
  for (std::size_t c = 0; c < start.cameras.size(); ++c) {
    auto& cam = start.cameras[c];
    cam.world_to_camera =
        Eigen::AngleAxisd(0.01, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()) *
        cam.world_to_camera;
    cam.t += 0.01 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    cam.lens[0] *= 1.01;
    cam.lens[1] *= 0.99;
    cam.lens[2] += 2;
    cam.lens[4] *= 0.9;
  }
  for (std::size_t b = 1; b < start.boards.size(); ++b)
    start.boards[b].t += 0.01 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  const BundleReport r = bundle_adjust(start);
  EXPECT_GT(r.initial_rms_px, 1.0);
  EXPECT_LT(r.final_rms_px, 1e-4);
  for (std::size_t c = 0; c < start.cameras.size(); ++c) {
    EXPECT_NEAR((start.cameras[c].t - truth.cameras[c].t).norm(), 0, 1e-6) << c;
    EXPECT_NEAR((start.cameras[c].lens - truth.cameras[c].lens).norm(), 0, 1e-4) << c;
  }
}

TEST(CaptureFolder, ListsAndRefuses) {
  const fs::path dir = fs::temp_directory_path() / ("ti-capture-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_THROW(ti::calibration::list_capture(dir), ti::core::Error);  // empty
  for (const char* name :
       {"cluster-2-colour-000001.png", "cluster-2-reference-000000.png", "notes.txt"})
    std::ofstream(dir / name) << "x";
  const auto images = ti::calibration::list_capture(dir);
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].frame, 0);
  EXPECT_EQ(images[0].role, CameraRole::kReference);
  EXPECT_EQ(images[1].cluster, 2);
  EXPECT_EQ(ti::calibration::capture_file_name(2, CameraRole::kColour, 1),
            "cluster-2-colour-000001.png");
  std::ofstream(dir / "cluster-2-left-000001.png") << "x";
  try {
    ti::calibration::list_capture(dir);
    FAIL();
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cluster-2-left-000001.png"), std::string::npos);
  }
  fs::remove_all(dir);

  ti::calibration::ViewCollector views{ChessBoard{}};
  EXPECT_FALSE(views.add(0, CameraRole::kReference, 0, cv::Mat(240, 320, CV_8UC1, 128)));
  EXPECT_THROW(views.add(0, CameraRole::kReference, 1, cv::Mat(120, 160, CV_8UC1, 128)),
               ti::core::Error);
}

// A whole calibration of a six-cluster studio rig from a short rendered board capture (one turn
// of 24 s), compared with the rig it was rendered with. Six clusters 60 degrees apart share
// fewer views than twelve, and the capture is a fifth of the default: the bounds are looser than
// the targets, which ti-calibrate --studio measures on the twelve-cluster rig
// (docs/calibration.md).
TEST(RigCalibration, SmallStudioRig) {
  const ti::core::Rig truth = ti::studio::make_studio_rig({.clusters = 6});
  ti::studio::BoardCaptureOptions capture;
  capture.motion.turn_s = 24;
  capture.frames = 20 + 24 * 5;
  ti::calibration::ViewCollector collector(capture.board);
  ti::studio::render_board_capture(
      truth, capture, [&](int cluster, CameraRole role, int frame, const cv::Mat& image) {
        collector.add(cluster, role, frame, image);
      });
  ti::calibration::CalibrationOptions options;
  options.board = capture.board;
  for (int f = 0; f < 20; ++f)
    options.floor_frames.insert(f);
  const auto result = ti::calibration::calibrate_rig(collector.views(), options);
  ASSERT_EQ(result.rig.clusters.size(), 6u);
  for (const auto& c : result.cameras)
    EXPECT_LT(c.rms_px, 0.3) << ti::calibration::camera_name(c.cluster, c.role);
  EXPECT_GE(result.floor_points, 6);
  const auto d = ti::calibration::compare_rigs(result.rig, truth);
  std::printf(
      "6-cluster rig: rms %.3f px; centres within %.2f mm, orientations within %.3f deg "
      "(after alignment %.2f mm, %.3f deg), focal lengths within %.3f %%\n",
      result.rms_px, d.max_centre_mm, d.max_angle_deg, d.max_aligned_centre_mm,
      d.max_aligned_angle_deg, d.max_focal_percent);
  // Measured: 3.7 mm, 0.38 deg, 0.17 % (the twelve-cluster rig from the default capture: 1 mm,
  // 0.08 deg). A corner put in the wrong order, a wrong derivative or a wrong world frame gives
  // centimetres and degrees.
  EXPECT_LT(d.max_centre_mm, 6.0);
  EXPECT_LT(d.max_angle_deg, 0.6);
  EXPECT_LT(d.max_focal_percent, 0.3);

  // Too few views of a camera: refused, naming it.
  auto views = collector.views();
  views[5].views.erase(std::next(views[5].views.begin(), 3), views[5].views.end());
  try {
    ti::calibration::calibrate_rig(views, options);
    FAIL();
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cluster 1 second saw the whole board in 3 frames"),
              std::string::npos)
        << e.what();
  }
  // No floor frames: refused.
  options.floor_frames = {100000};
  EXPECT_THROW(ti::calibration::calibrate_rig(collector.views(), options), ti::core::Error);
}

}  // namespace
