#include "chess_board.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "error.h"

namespace ti::core {

std::vector<Eigen::Vector3d> ChessBoard::corners() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(std::size_t(corner_count()));
  const double x0 = -pattern_width_m() / 2, y0 = -pattern_height_m() / 2;
  for (int j = 0; j < corners_y(); ++j)
    for (int i = 0; i < corners_x(); ++i)
      out.emplace_back(x0 + (i + 1) * square_m, y0 + (j + 1) * square_m, 0.0);
  return out;
}

int ChessBoard::colour_at(double x, double y) const {
  const double hw = pattern_width_m() / 2, hh = pattern_height_m() / 2;
  if (std::abs(x) > hw + margin_m || std::abs(y) > hh + margin_m)
    return -1;
  if (std::abs(x) >= hw || std::abs(y) >= hh)
    return 1;
  const int ix = std::min(squares_x - 1, int(std::floor((x + hw) / square_m)));
  const int iy = std::min(squares_y - 1, int(std::floor((y + hh) / square_m)));
  return (ix + iy) % 2 == 0 ? 0 : 1;
}

std::string ChessBoard::to_string() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%dx%d@%g+%g", squares_x, squares_y, square_m, margin_m);
  return buf;
}

void ChessBoard::validate() const {
  if (squares_x < 3 || squares_y < 3 || squares_x > 100 || squares_y > 100)
    throw Error("chessboard " + to_string() + ": square counts must be 3..100");
  if ((squares_x + squares_y) % 2 == 0)
    throw Error("chessboard " + to_string() +
                ": one square count must be odd and the other even (as 10x7), so that the "
                "board's corners can be told apart");
  if (!(square_m > 0) || !(margin_m >= 0) || !std::isfinite(square_m) || !std::isfinite(margin_m))
    throw Error("chessboard " + to_string() + ": the square side must be positive");
}

namespace {

bool parse_int(std::string_view s, int& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty() || s.size() > 40)
    return false;
  const std::string copy(s);
  char* end = nullptr;
  out = std::strtod(copy.c_str(), &end);
  return end == copy.c_str() + copy.size() && std::isfinite(out);
}

}  // namespace

ChessBoard parse_chess_board(std::string_view text) {
  const auto fail = [&] {
    return Error("chessboard \"" + std::string(text) +
                 "\": expected SQUARESxSQUARES@SIDE[+MARGIN], e.g. 9x6@0.08+0.04 (metres)");
  };
  const std::size_t x = text.find('x'), at = text.find('@');
  if (x == std::string_view::npos || at == std::string_view::npos || at < x)
    throw fail();
  ChessBoard b;
  std::string_view lengths = text.substr(at + 1);
  const std::size_t plus = lengths.find('+');
  if (!parse_int(text.substr(0, x), b.squares_x) ||
      !parse_int(text.substr(x + 1, at - x - 1), b.squares_y) ||
      !parse_double(lengths.substr(0, plus), b.square_m))
    throw fail();
  if (plus != std::string_view::npos && !parse_double(lengths.substr(plus + 1), b.margin_m))
    throw fail();
  b.validate();
  return b;
}

}  // namespace ti::core
