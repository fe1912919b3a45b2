// A whole rig's calibration capture rendered by the studio: every cluster's four cameras, frame
// by frame, with the calibration board carried through the room (board_motion.h) instead of the
// performer; what a triggered rig records while someone walks the board around. The images
// are handed to a sink; calibration/board_capture.h reads such a capture back from a folder.
//
// Thread-safety: render_board_capture() runs `threads` workers, each with its own studio
// instances; `sink` is called from all of them (it must be thread-safe).
#pragma once

#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>

#include "board_motion.h"
#include "core/chess_board.h"
#include "core/rig.h"

namespace ti::studio {

struct BoardCaptureOptions {
  core::ChessBoard board;
  BoardMotionOptions motion;
  int frames = 620;       // 124 s: 4 s on the floor and two turns
  double frame_rate = 5;  // a calibration capture needs no more
  std::uint64_t seed = 0;
  int threads = 2;
};

// Frame n shows the board at time n / frame_rate; `sink(cluster, role, frame, image)` receives
// each image (CV_8UC1 grey, CV_8UC3 RGB for the colour camera). Exceptions from `sink` stop the
// capture and are rethrown.
void render_board_capture(
    const core::Rig& rig, const BoardCaptureOptions& options,
    const std::function<void(int, core::CameraRole, int, const cv::Mat&)>& sink);

}  // namespace ti::studio
