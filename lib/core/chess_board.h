// A printed chessboard calibration target: its squares, its corners in the board's own frame,
// and which side is which.
//
// Board frame (OpenCV's convention for calibration objects): origin at the centre of the
// pattern; x along a row of squares (to the right, looking at the printed face), y down a column,
// z = x cross y, pointing into the board (away from someone looking at the printed face). The
// printed face is the plane z = 0 and faces -z.
//
// The square counts must differ in parity (for example 9 x 6): then the square in the top-left
// corner is black and the one in the bottom-right corner white, so that a view of the board
// tells its top-left corner from its bottom-right one (detection relies on it).
//
// Thread-safety: a value type.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace ti::core {

struct ChessBoard {
  int squares_x = 9;       // squares along a row
  int squares_y = 6;       // squares down a column
  double square_m = 0.08;  // side of one square
  double margin_m = 0.04;  // white border around the squares

  int corners_x() const { return squares_x - 1; }
  int corners_y() const { return squares_y - 1; }
  int corner_count() const { return corners_x() * corners_y(); }
  double pattern_width_m() const { return squares_x * square_m; }
  double pattern_height_m() const { return squares_y * square_m; }

  // The inner corners in the board frame, row by row: corner (i, j), i along x and j along y,
  // is element j * corners_x() + i.
  std::vector<Eigen::Vector3d> corners() const;

  // The printed colour at (x, y) of the board frame: 0 black, 1 white (the margin is white);
  // -1 outside the board.
  int colour_at(double x, double y) const;

  // "10x7@0.1" (squares x, squares y, square side in metres), as parse_chess_board reads it.
  std::string to_string() const;

  // Throws Error when the counts are below 3 or of equal parity, or a length is not positive.
  void validate() const;
};

// Reads "10x7@0.1" or "10x7@0.1+0.05" (squares along a row x down a column @ square side in
// metres [+ white margin in metres]). Throws Error naming the text.
ChessBoard parse_chess_board(std::string_view text);

}  // namespace ti::core
