// Bundle adjustment of a camera rig observing a planar target: every camera's pose and lens and
// every pose of the target, refined together to minimise the reprojection error of the target's
// points (Levenberg-Marquardt; the target poses are eliminated by the Schur complement, so that
// each step solves only for the cameras). A Huber loss keeps a badly located corner from
// pulling the solution.
//
// Poses are updated by left-multiplied small rotations. Target poses marked fixed (the board on
// the floor, which defines the world frame) do not move: they fix the gauge.
//
// Thread-safety: pure functions on the problem they are given.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "projection.h"

namespace ti::calibration {

struct AdjustedCamera {
  Eigen::Matrix3d world_to_camera = Eigen::Matrix3d::Identity();  // X_c = R X_w + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  LensParameters lens = LensParameters::Zero();
};

struct AdjustedBoard {
  Eigen::Matrix3d board_to_world = Eigen::Matrix3d::Identity();  // X_w = R X_b + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool fixed = false;
};

// One camera's sight of one target pose: image positions of the target's points, in the order
// of BundleProblem::points.
struct BoardView {
  int camera = 0, board = 0;
  std::vector<Eigen::Vector2d> pixels;
};

struct BundleProblem {
  std::vector<Eigen::Vector3d> points;  // the target's points in its own frame
  std::vector<AdjustedCamera> cameras;
  std::vector<AdjustedBoard> boards;
  std::vector<BoardView> views;
};

struct BundleOptions {
  int max_iterations = 60;
  double huber_px = 1.0;
  double relative_tolerance = 1e-10;  // stop when a step lowers the cost by less than this
};

struct BundleReport {
  int iterations = 0;
  double initial_rms_px = 0, final_rms_px = 0;
};

BundleReport bundle_adjust(BundleProblem& problem, const BundleOptions& options = {});

// Reprojection errors (pixels) of one view's points under the problem's current estimate.
std::vector<double> reprojection_errors(const BundleProblem& problem, const BoardView& view);

}  // namespace ti::calibration
