#include "board_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ti::studio {

Eigen::Isometry3d floor_board_pose(const core::ChessBoard& board, int k) {
  const double pi = std::numbers::pi, deg = pi / 180;
  const double azimuth = (45 + 90 * k) * deg;
  // Facing +z, upright: x along +x (the viewer's right), y down, z into the board (-z); then
  // leaning back (its top away from the viewer) and turned to face azimuth `azimuth`.
  Eigen::Matrix3d facing;
  facing.col(0) = Eigen::Vector3d::UnitX();
  facing.col(1) = -Eigen::Vector3d::UnitY();
  facing.col(2) = -Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(-10 * deg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            facing;
  // The bottom edge's middle (board frame (0, h / 2 + margin, 0)) on the floor.
  const Eigen::Vector3d bottom(0, board.pattern_height_m() / 2 + board.margin_m, 0);
  const Eigen::Vector3d foot = 0.4 * Eigen::Vector3d(std::sin(azimuth), 0, std::cos(azimuth));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  pose.translation() = foot - r * bottom;
  return pose;
}

BoardPlacement board_placement(double t_s, const core::ChessBoard& board,
                               const BoardMotionOptions& o) {
  BoardPlacement p;
  if (t_s < o.floor_s) {
    p.board_to_world = floor_board_pose(board, std::min(3, int(4 * t_s / o.floor_s)));
    p.on_floor = true;
    return p;
  }
  const double pi = std::numbers::pi, deg = pi / 180;
  const double t = t_s - o.floor_s;
  // The carrier wanders over the workspace (periods without a common multiple, so that the
  // positions do not repeat with the facing direction) and raises and lowers the board.
  const Eigen::Vector3d centre(0.5 * std::sin(2 * pi * t / 11.3),
                               1.05 + 0.25 * std::sin(2 * pi * t / 6.7 + 0.5),
                               0.5 * std::sin(2 * pi * t / 8.9 + 1.3));
  // The printed face turns towards azimuth a (the cluster at azimuth a sees it head on), with
  // tilts up and down, left and right, and a roll in its own plane.
  const double azimuth = 2 * pi * t / o.turn_s;
  const double yaw = 35 * deg * std::sin(2 * pi * t / 5.3 + 0.7);
  const double pitch = 35 * deg * std::sin(2 * pi * t / 7.1);
  const double roll = 20 * deg * std::sin(2 * pi * t / 9.7 + 2.1);
  // Facing +z (towards cluster 0) before the turn: board z (into the board) along -z, board x
  // along +x (the viewer's right), board y down.
  Eigen::Matrix3d facing;
  facing.col(0) = Eigen::Vector3d::UnitX();
  facing.col(1) = -Eigen::Vector3d::UnitY();
  facing.col(2) = -Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(azimuth + yaw, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            facing *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.board_to_world.linear() = r;
  p.board_to_world.translation() = centre;
  return p;
}

}  // namespace ti::studio
