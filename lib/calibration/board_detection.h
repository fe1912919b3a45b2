// Finding a chessboard (core/chess_board.h) in a camera image.
//
// The inner corners are located with OpenCV (cv::findChessboardCornersSB, refined to a fraction
// of a pixel by cv::cornerSubPix) and put in the board's own order (ChessBoard::corners()):
// OpenCV may return them starting from any corner; the handedness of the grid and the colour of
// its squares (the board's square counts differ in parity) tell which corner is the board's
// first, so that every camera of the rig names each corner the same way.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/chess_board.h"

namespace ti::calibration {

// The board's inner corners in `image` (CV_8UC1, or CV_8UC3 RGB), in ChessBoard::corners()
// order, in pixels (OpenCV's convention: (0, 0) is the centre of the top-left pixel); nullopt
// when the whole printed face is not seen (a view of its back, a board partly outside the image
// or too small).
std::optional<std::vector<Eigen::Vector2d>> detect_chess_board(const cv::Mat& image,
                                                               const core::ChessBoard& board);

}  // namespace ti::calibration
