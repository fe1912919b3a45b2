#include "board_detection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace ti::calibration {

namespace {

// Bilinear sample of a CV_8UC1 image.
double sample(const cv::Mat& gray, const Eigen::Vector2d& p) {
  const double x = std::clamp(p.x(), 0.0, gray.cols - 1.001);
  const double y = std::clamp(p.y(), 0.0, gray.rows - 1.001);
  const int x0 = int(x), y0 = int(y);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int xx, int yy) { return double(gray.at<std::uint8_t>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

}  // namespace

std::optional<std::vector<Eigen::Vector2d>> detect_chess_board(const cv::Mat& image,
                                                               const core::ChessBoard& board) {
  board.validate();
  cv::Mat gray;
  if (image.type() == CV_8UC3)
    cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  else if (image.type() == CV_8UC1)
    gray = image;
  else
    throw core::Error("chessboard detection: the image must be 8-bit grey or RGB");
  const int nx = board.corners_x(), ny = board.corners_y();
  // The sector-based detector finds more boards than the classic one (small, slanted, near the
  // lens's edge) in a fraction of its time; a 5 x 5 corner refinement then halves its error
  // (studio capture: 0.26 -> 0.14 px rms against the true corners, docs/calibration.md).
  std::vector<cv::Point2f> found;
  if (!cv::findChessboardCornersSB(gray, cv::Size(nx, ny), found, 0) ||
      int(found.size()) != nx * ny)
    return std::nullopt;
  double side = 1e9;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i)
      side = std::min(side, double(cv::norm(found[j * nx + i + 1] - found[j * nx + i])));
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i < nx; ++i)
      side = std::min(side, double(cv::norm(found[(j + 1) * nx + i] - found[j * nx + i])));
  if (side < 4)
    return std::nullopt;  // too small to locate well
  cv::cornerSubPix(gray, found, cv::Size(2, 2), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-3));

  // The four orders a grid of nx x ny can come in; the right one has the board's handedness
  // (x right, y down on the printed face: a positive cross product in the image, whose y axis is
  // down) and black squares where (i + j) is even.
  std::vector<Eigen::Vector2d> best;
  double best_contrast = 0;
  for (int order = 0; order < 4; ++order) {
    const bool flip_x = order & 1, flip_y = order & 2;
    std::vector<Eigen::Vector2d> g(std::size_t(nx) * ny);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const cv::Point2f& p = found[(flip_y ? ny - 1 - j : j) * nx + (flip_x ? nx - 1 - i : i)];
        g[std::size_t(j) * nx + i] = Eigen::Vector2d(p.x, p.y);
      }
    const Eigen::Vector2d a = g[1] - g[0], b = g[nx] - g[0];
    if (a.x() * b.y() - a.y() * b.x() <= 0)
      continue;
    // Mean of the squares that should be white minus those that should be black.
    double white = 0, black = 0;
    int nw = 0, nb = 0;
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        const std::size_t k = std::size_t(j) * nx + i;
        const double v = sample(gray, (g[k] + g[k + 1] + g[k + nx] + g[k + nx + 1]) / 4);
        if ((i + j) % 2 == 0) {
          black += v;
          ++nb;
        } else {
          white += v;
          ++nw;
        }
      }
    const double contrast = white / std::max(nw, 1) - black / std::max(nb, 1);
    if (contrast > best_contrast) {
      best_contrast = contrast;
      best = std::move(g);
    }
  }
  if (best.empty())
    return std::nullopt;
  return best;
}

}  // namespace ti::calibration
