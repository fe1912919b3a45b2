// The skeleton codec's per-link cylindrical grids and the atlas that holds them all in one image
// (docs/bitstream.md, "Link grids").
//
// Link coordinates. Link l's cylinder has its origin at the link's rest joint o, its axis a from
// joint to tip, and a reference direction e1 perpendicular to a: the world axis (x, y or z, in
// that order of preference on ties) least aligned with a, made perpendicular to a; e2 = a x e1.
// A rest-frame point p has height h = (p - o).a, angle theta = atan2((p - o).e2, (p - o).e1) in
// [0, 2 pi) and radius r (its distance from the axis). The grid is theta x h: `width` columns
// over the full turn and `height` rows over [h_min, h_max], the heights the link's points cover
// in the key frame (which reach beyond [0, L] at the ends of a link: the top of the head, the
// finger tips, the rounded joints). A cell holds one radius and one colour.
//
// Grid size (the original method): S = sqrt(|P| / (pi R H)) cells per metre, width = 2 pi R S,
// height = H S, so the grid has 2 |P| cells; |P| is the link's point count in the key frame, R
// the median radius of those points and H = h_max - h_min. A grid at residual level x % has
// round(sqrt(x / 100) x) the columns and rows (at least one of each), so x % of the cells; fine
// cell (i, j) belongs to coarse cell (i * w' / w, j * h' / h).
//
// Atlas. The grids of all links are packed into one image so that one PNG and one JPEG carry
// them (a JPEG per link would spend more on its tables than on the residuals). Each grid takes a
// box whose sides are rounded up to multiples of 16 (JPEG's 4:2:0 blocks never mix links); boxes
// are placed in shelves, tallest first (ties: lower link index first), left to right within an
// atlas width of max(widest box, sqrt(total box area) rounded up to 16).
//
// Thread-safety: value types and pure functions.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/skeleton.h"

namespace ti::codec {

inline constexpr int kAtlasAlign = 16;
inline constexpr int kMaxGridSide = 4096;

struct LinkFrame {
  Eigen::Vector3f origin_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis = Eigen::Vector3f::UnitY();
  Eigen::Vector3f e1 = Eigen::Vector3f::UnitX(), e2 = Eigen::Vector3f::UnitZ();
};
LinkFrame link_frame(const core::Link& link);

// atan2(y, x) taken into [0, 2 pi), within 2e-5 rad: a polynomial, as fast as the encoder needs
// (the angle only picks a column, and a column is at least 1/4096 of a turn). 0 for (0, 0).
inline float turn_angle(float x, float y) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (!(hi > 0))
    return 0;
  const float t = lo / hi, t2 = t * t;
  // atan(t) on [0, 1]
  float a = ((((-0.0117212f * t2 + 0.05265332f) * t2 - 0.11643287f) * t2 + 0.19354346f) * t2 -
             0.33262347f) *
                t2 +
            0.99997726f;
  a *= t;
  if (ay > ax)
    a = float(M_PI / 2) - a;
  if (x < 0)
    a = float(M_PI) - a;
  if (y < 0)
    a = float(2 * M_PI) - a;
  return a >= float(2 * M_PI) ? 0.0f : a;
}

struct GridShape {
  int width = 0, height = 0;  // 0 x 0: the link has no grid
  float h_min_m = 0, h_max_m = 0;
  bool empty() const { return width == 0 || height == 0; }
  std::size_t cells() const { return std::size_t(width) * std::size_t(height); }
};

// The original method's grid for `points` points of median radius `radius_m` over heights
// [h_min_m, h_max_m], with `cells_per_point` times as many cells as points (the original
// method's 2 by default); empty when points is 0. Sides are clamped to [1, kMaxGridSide].
GridShape grid_shape(std::size_t points, double radius_m, float h_min_m, float h_max_m,
                     double cells_per_point = 2);

// Columns and rows at residual level `level` (1..100) of a grid of `width` x `height`.
int scaled_side(int side, int level);

struct AtlasBox {
  int x = 0, y = 0;           // top-left in the atlas
  int width = 0, height = 0;  // the grid's (the box is rounded up to kAtlasAlign)
};

struct AtlasLayout {
  int width = 0, height = 0;    // of the atlas, multiples of kAtlasAlign (0 x 0 when empty)
  std::vector<AtlasBox> boxes;  // per grid, in input order (0 x 0 boxes for empty grids)
  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
};

// Packs grids of the given sizes (width, height per grid; 0 x 0 for none).
AtlasLayout pack_atlas(std::span<const Eigen::Vector2i> sizes);

// Fills the empty cells of each box (mask == 0) of a `channels`-channel atlas from the filled
// ones: along each row from the nearest filled cell (the row wraps round, as theta does), and
// rows without any filled cell from the nearest row with one (the upper one on a tie). A box
// without any filled cell is left as it is. Then, when `pad` is set, the box's padding up to
// kAtlasAlign is copied from its last column and row, so that JPEG sees no edge there.
template <typename T>
void fill_empty_cells(const AtlasLayout& atlas, std::span<const std::uint8_t> mask,
                      std::span<T> image, int channels, bool pad);

// Closes the holes of a mask of atlas cells (1 = filled), box by box: `iterations` dilations
// by a 3 x 3 square (the columns wrapping round, rows not: a cell on the first or last row has
// fewer neighbours) and then as many erosions. Cells outside the boxes are left as they are.
void close_mask(const AtlasLayout& atlas, std::span<std::uint8_t> mask, int iterations);

// Smooths the values of the weighted cells of each box (weight > 0; the others are left as they
// are): each becomes the weighted mean over the cells within `radius` cells of it along its row
// (wrapping round) and its column, weighted by weight x exp(-(di^2 + dj^2) / radius^2) (a
// normalised convolution). radius 0: no change.
void smooth_cells(const AtlasLayout& atlas, std::span<const std::uint32_t> weight,
                  std::span<float> values, int radius);

}  // namespace ti::codec
