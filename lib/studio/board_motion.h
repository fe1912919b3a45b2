// A calibration board carried through the studio, as a person does for a rig calibration
// (docs/calibration.md): first stood on the floor (its bottom edge on the floor, leaning a
// little) at four places around the room's centre, which shows the calibration where the floor
// is, then held up and walked around the workspace, turned to face every cluster in turn and
// tilted, so that each camera sees it at many angles and neighbouring clusters see it together.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Geometry>

#include "core/chess_board.h"

namespace ti::studio {

struct BoardMotionOptions {
  double floor_s = 4.0;  // seconds on the floor at the start (four places, a quarter each)
  double turn_s = 60.0;  // seconds for the board's facing direction to go once around the room
};

struct BoardPlacement {
  Eigen::Isometry3d board_to_world = Eigen::Isometry3d::Identity();
  bool on_floor = false;
};

// Where `board` is at time t (any t >= 0; the walk repeats every turn_s seconds in facing, not
// in position).
BoardPlacement board_placement(double t_s, const core::ChessBoard& board,
                               const BoardMotionOptions& options = {});

// The board standing on the floor at place k (0..3): 0.4 m from the room's centre at azimuth
// 45 + 90 k degrees, facing outwards, leaning back 10 degrees, its bottom edge (the margin's
// outer edge) on the floor.
Eigen::Isometry3d floor_board_pose(const core::ChessBoard& board, int k);

}  // namespace ti::studio
