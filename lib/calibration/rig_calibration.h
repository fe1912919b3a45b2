// Calibration of the whole rig from a chessboard capture (docs/calibration.md): every camera's
// lens (focal lengths, principal point, k1 k2 p1 p2; k3 = 0) and pose in one world frame. The
// board standing on the floor at the start of the capture gives the floor (y = 0, y up): its
// bottom edge touches it, at several places; the origin is on the floor below the mean of the
// reference cameras' centres (the middle of the rig), and +z points towards the first cluster's
// reference camera.
//
// Steps:
// 1. each camera alone: cv::calibrateCamera on up to `initial_views` of its views spread over
//    the capture, then every view's board pose by cv::solvePnP;
// 2. poses in one frame: the cameras that saw the board's first pose on the floor, then,
// repeatedly,
//    the board poses those cameras saw and the cameras that saw those board poses (a breadth
//    first walk of the camera-board graph), each camera from the board pose that explains its
//    other views best;
// 3. a bundle adjustment of all cameras and board poses together (bundle_adjustment.h), again
//    without the views it does not explain;
// 4. the floor plane fitted to the board's bottom edge in the floor frames, and the world frame
//    from it and the cameras.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/chess_board.h"
#include "core/rig.h"

namespace ti::calibration {

// What one camera saw: the board's corners (ChessBoard::corners() order) per capture frame.
struct CameraViews {
  int cluster = 0;
  core::CameraRole role = core::CameraRole::kReference;
  int width = 0, height = 0;
  std::map<int, std::vector<Eigen::Vector2d>> views;  // frame number -> corners
};

struct CalibrationOptions {
  core::ChessBoard board;
  // Frames in which the board stands on the floor, its bottom edge (the margin's outer edge)
  // touching it, at three places or more: they show where the floor is.
  std::set<int> floor_frames;
  int min_views = 8;        // fewer views of a camera: an error naming it
  int initial_views = 30;   // views per camera for its first, single-camera calibration
  int max_iterations = 60;  // of the bundle adjustment
  double outlier_px = 1.0;  // views above max(this, 6 x the median view) rms are dropped
};

struct CameraReport {
  int cluster = 0;
  core::CameraRole role = core::CameraRole::kReference;
  int views = 0;        // frames in which it saw the board
  int floor_views = 0;  // of which with the board on the floor
  int rejected = 0;     // views the adjusted rig did not explain, left out
  double rms_px = 0;    // reprojection error after the bundle adjustment
  double max_px = 0;
  double initial_rms_px = 0;  // of its single-camera calibration
};

struct RigCalibration {
  core::Rig rig;
  std::vector<CameraReport> cameras;  // in the rig's order
  int board_poses = 0;                // distinct board poses adjusted (the floor counts once)
  int iterations = 0;
  double initial_rms_px = 0, rms_px = 0;  // over all corners, before and after the adjustment
  int floor_points = 0;                   // points of the board's bottom edge that gave the floor
  double floor_rms_mm = 0;                // their distance from the fitted floor plane
};

// Throws core::Error naming the camera when one saw the board too rarely, when no camera saw it
// on the floor, when a camera shares no board pose with the others, or when a cluster lacks one
// of its four cameras. `progress`, when given, receives a line per step.
RigCalibration calibrate_rig(const std::vector<CameraViews>& cameras,
                             const CalibrationOptions& options,
                             const std::function<void(const std::string&)>& progress = {});

// "cluster 3 colour"
std::string camera_name(int cluster, core::CameraRole role);

}  // namespace ti::calibration
