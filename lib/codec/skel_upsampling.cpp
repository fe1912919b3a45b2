#include "skel_upsampling.h"

#include <climits>
#include <cmath>

#include "core/cpu_time.h"
#include "skel_model_internal.h"

namespace ti::codec {
namespace {

// The radius of a hidden cell in the reconstruction: no radius is near it.
constexpr float kHidden = 1e30f;

// One sub-cell of the u x u a cell becomes: bilinear between the cell and its three neighbours
// towards the sub-cell's centre (horizontal at column offset dx, vertical at row offset dy,
// diagonal at both), with weights w0 (the cell) and w[0..2].
struct SubCell {
  int a = 0, b = 0, dx = 0, dy = 0;
  float w0 = 1, w[3] = {0, 0, 0};
};

// A sub-cell's neighbourhood for n cells: the cell (c), its horizontal (h), vertical (v) and
// diagonal (d) neighbours; each a radius and three colour channels.
struct Neighbourhood {
  const float* radius[4];     // c, h, v, d
  const float* colour[3][4];  // per channel: c, h, v, d
};

// One sub-cell's radius and colour for n cells: blended from the cell and its neighbours, each
// where its radius is within `blend` of the cell's and replaced by the cell's where not. One
// loop without branches over plain arrays, so that it runs four cells at a time.
void blend_sub_cell(const SubCell& sc, const Neighbourhood& nb, float blend, std::size_t n,
                    float* __restrict radius, std::int32_t* __restrict red,
                    std::int32_t* __restrict green, std::int32_t* __restrict blue) {
  const float w0 = sc.w0, w1 = sc.w[0], w2 = sc.w[1], w3 = sc.w[2];
  const float* __restrict c = nb.radius[0];
  const float* __restrict h = nb.radius[1];
  const float* __restrict v = nb.radius[2];
  const float* __restrict d = nb.radius[3];
  const float* __restrict rc = nb.colour[0][0];
  const float* __restrict rh = nb.colour[0][1];
  const float* __restrict rv = nb.colour[0][2];
  const float* __restrict rd = nb.colour[0][3];
  const float* __restrict gc = nb.colour[1][0];
  const float* __restrict gh = nb.colour[1][1];
  const float* __restrict gv = nb.colour[1][2];
  const float* __restrict gd = nb.colour[1][3];
  const float* __restrict bc = nb.colour[2][0];
  const float* __restrict bh = nb.colour[2][1];
  const float* __restrict bv = nb.colour[2][2];
  const float* __restrict bd = nb.colour[2][3];
  for (std::size_t i = 0; i < n; ++i) {
    const float r = c[i], r1 = h[i], r2 = v[i], r3 = d[i];
    const bool m1 = std::abs(r1 - r) <= blend, m2 = std::abs(r2 - r) <= blend,
               m3 = std::abs(r3 - r) <= blend;
    radius[i] = w0 * r + w1 * (m1 ? r1 : r) + w2 * (m2 ? r2 : r) + w3 * (m3 ? r3 : r);
    const float kr = rc[i], kr1 = rh[i], kr2 = rv[i], kr3 = rd[i];
    const float kg = gc[i], kg1 = gh[i], kg2 = gv[i], kg3 = gd[i];
    const float kb = bc[i], kb1 = bh[i], kb2 = bv[i], kb3 = bd[i];
    // (in int32, four to a vector like the floats; the caller narrows them)
    red[i] =
        int(w0 * kr + w1 * (m1 ? kr1 : kr) + w2 * (m2 ? kr2 : kr) + w3 * (m3 ? kr3 : kr) + 0.5f);
    green[i] =
        int(w0 * kg + w1 * (m1 ? kg1 : kg) + w2 * (m2 ? kg2 : kg) + w3 * (m3 ? kg3 : kg) + 0.5f);
    blue[i] =
        int(w0 * kb + w1 * (m1 ? kb1 : kb) + w2 * (m2 ? kb2 : kb) + w3 * (m3 ? kb3 : kb) + 0.5f);
  }
}

std::vector<SubCell> sub_cells(int u) {
  std::vector<SubCell> sub;
  for (int b = 0; b < u; ++b)
    for (int a = 0; a < u; ++a) {
      const float ox = (float(a) + 0.5f) / float(u) - 0.5f,
                  oy = (float(b) + 0.5f) / float(u) - 0.5f;
      const float wx = std::abs(ox), wy = std::abs(oy);
      sub.push_back({a,
                     b,
                     ox < 0 ? -1 : 1,
                     oy < 0 ? -1 : 1,
                     (1 - wx) * (1 - wy),
                     {wx * (1 - wy), (1 - wx) * wy, wx * wy}});
    }
  return sub;
}

// Every atlas pixel's radius in metres where its cell is shown, kHidden elsewhere (so that it
// never blends); no branch, as about a third of the cells are shown in no particular pattern.
// Returns the number of cells shown.
std::size_t shown_radii(const SkelModel& m, std::vector<float>& radius_m) {
  const std::size_t pixels = m.atlas.pixels();
  radius_m.resize(pixels);
  const float none = kHidden;
  std::size_t n = 0;
  for (std::size_t k = 0; k < pixels; ++k) {
    const float shown = float(m.on[k]);
    radius_m[k] = float(m.state_radius[k]) * float(kRadiusStep) * shown + (1 - shown) * none;
    n += m.on[k];
  }
  return n;
}

// The direction of sub-column i (of sub_w) about a link's axis, e1 and e2 spanning its angle, per
// coordinate c: dirs[c * sub_w + i].
void sub_column_directions(const Eigen::Vector3f& e1, const Eigen::Vector3f& e2, std::size_t sub_w,
                           std::vector<float>& dirs) {
  dirs.resize(3 * sub_w);
  for (std::size_t i = 0; i < sub_w; ++i) {
    const double t = 2 * M_PI * (double(i) + 0.5) / double(sub_w);
    const Eigen::Vector3f d = float(std::cos(t)) * e1 + float(std::sin(t)) * e2;
    for (std::size_t c = 0; c < 3; ++c)
      dirs[c * sub_w + i] = d[Eigen::Index(c)];
  }
}

// One link's grid as the reconstruction reads it: its box in the atlas (of width aw), its
// width w and height, and the atlas's radius (metres, kHidden where not shown) and colour planes.
struct LinkRows {
  const AtlasBox& box;
  int aw;
  std::size_t w;
  int height;
  const float* radius_m;
  const std::uint8_t* colour;
  std::size_t pixels;
};

// Upsample 1: the `count` shown cells of a row (columns shown[c], the row from atlas pixel
// `row`), one point each at its centre, `base` the link's axis at the row's height, into the
// cloud from point `out` on; returns the next point.
std::size_t emit_cells(const LinkRows& link, std::size_t row, const Eigen::Vector3f& base,
                       const std::vector<int>& shown, std::size_t count,
                       const std::vector<float>& dirs, float* xyz, std::uint8_t* rgb,
                       std::size_t out) {
  const std::size_t w = link.w;
  for (std::size_t c = 0; c < count; ++c) {
    const std::size_t i = std::size_t(shown[c]), k = row + i;
    const float r = link.radius_m[k];
    for (std::size_t d = 0; d < 3; ++d)
      xyz[3 * out + d] = base[Eigen::Index(d)] + r * dirs[d * w + i];
    for (std::size_t ch = 0; ch < 3; ++ch)
      rgb[3 * out + ch] = link.colour[ch * link.pixels + k];
    ++out;
  }
  return out;
}

// Rows j - 1, j, j + 1 of the link in three slots of `rows` (a row stays in its slot while it is
// needed, slot_row saying which row each slot holds; a row beyond the grid is all kHidden): per
// row rr its slot in slot_of[rr]. A slot holds the row's radius and colour, padded by one column
// each side with the other end of the row (the seam wraps): rows[(4 * slot + c) * (w + 2) + 1 +
// i], c = 0 radius, 1..3 colour.
void load_row_slots(const LinkRows& link, int j, int slot_row[3], std::vector<float>& rows,
                    int slot_of[3]) {
  const std::size_t w = link.w;
  const std::size_t stride = w + 2;
  const float none = kHidden;
  for (int rr = 0; rr < 3; ++rr) {
    const int jj = j + rr - 1;
    int slot = -1;
    for (int t = 0; t < 3; ++t)
      if (slot_row[t] == jj)
        slot = t;
    if (slot < 0) {
      for (int t = 0; t < 3 && slot < 0; ++t)
        if (slot_row[t] < j - 1 || slot_row[t] > j + 1)
          slot = t;
      slot_row[slot] = jj;
      float* __restrict dst = rows.data() + 4 * std::size_t(slot) * stride;
      if (jj < 0 || jj >= link.height) {
        std::fill_n(dst, stride, none);
      } else {
        const std::size_t src = pixel(link.box, link.aw, 0, jj);
        for (std::size_t i = 0; i < w; ++i)
          dst[1 + i] = link.radius_m[src + i];
        for (std::size_t ch = 0; ch < 3; ++ch)
          for (std::size_t i = 0; i < w; ++i)
            dst[(1 + ch) * stride + 1 + i] = float(link.colour[ch * link.pixels + src + i]);
        for (std::size_t c = 0; c < 4; ++c) {
          dst[c * stride] = dst[c * stride + w];
          dst[c * stride + w + 1] = dst[c * stride + 1];
        }
      }
    }
    slot_of[rr] = slot;
  }
}

// The 3 x 3 neighbourhood of each of the `count` shown cells of a row (columns shown[c]),
// gathered from the row slots: value ch (0 radius, 1..3 colour) of neighbour t (rows below to
// above, columns left to right; 4 is the cell) at near[(4 * t + ch) * count + c].
void gather_neighbourhoods(const std::vector<float>& rows, std::size_t stride, const int slot_of[3],
                           const std::vector<int>& shown, std::size_t count,
                           std::vector<float>& near) {
  near.resize(36 * count);
  const float* from[36];
  for (std::size_t t = 0; t < 9; ++t)
    for (std::size_t ch = 0; ch < 4; ++ch)
      from[4 * t + ch] = rows.data() + (4 * std::size_t(slot_of[t / 3]) + ch) * stride +
                         std::ptrdiff_t(t % 3);  // column i + dx at 1 + i + dx
  float* __restrict gathered = near.data();
  for (std::size_t c = 0; c < count; ++c) {
    const int i = shown[c];
#pragma GCC unroll 36
    for (std::size_t v = 0; v < 36; ++v)
      gathered[v * count + c] = from[v][i];
  }
}

// Each sub-cell's radius and colour for the `count` shown cells of a row, four cells at a time,
// from their gathered neighbourhoods: sub_radius[q * count + c], sub_rgb[(3 * q + ch) * count + c].
void blend_row(const std::vector<SubCell>& sub, const std::vector<float>& gathered,
               std::size_t count, float blend, std::vector<float>& sub_radius,
               std::vector<std::int32_t>& sub_rgb) {
  const std::size_t uu = sub.size();
  sub_radius.resize(uu * count);
  sub_rgb.resize(3 * uu * count);
  for (std::size_t q = 0; q < uu; ++q) {
    const SubCell& sc = sub[q];
    const auto near = [&](int t, std::size_t ch) {
      return gathered.data() + (4 * std::size_t(t) + ch) * count;
    };
    Neighbourhood nb;
    for (std::size_t ch = 0; ch < 4; ++ch) {
      const float** to = ch == 0 ? nb.radius : nb.colour[ch - 1];
      to[0] = near(4, ch);
      to[1] = near(4 + sc.dx, ch);
      to[2] = near(4 + 3 * sc.dy, ch);
      to[3] = near(4 + 3 * sc.dy + sc.dx, ch);
    }
    std::int32_t* rgb_q = sub_rgb.data() + 3 * q * count;
    blend_sub_cell(sc, nb, blend, count, sub_radius.data() + q * count, rgb_q, rgb_q + count,
                   rgb_q + 2 * count);
  }
}

}  // namespace

void reconstruct(const SkelModel& m, const SkelDecoderOptions& options,
                 const std::vector<Eigen::Isometry3d>& transforms, ReconstructScratch& s,
                 core::PointCloud& cloud, double& cpu_ms) {
  const double start_ms = core::thread_cpu_ms();
  const int u = options.upsample;
  const std::size_t uu = std::size_t(u) * std::size_t(u);
  const std::size_t pixels = m.atlas.pixels();
  const std::size_t n = shown_radii(m, s.radius_m);
  const float* radius_m = s.radius_m.data();
  const std::uint8_t* colour = m.state_colour.data();
  cloud.set_has_cluster(false);
  cloud.resize(n * uu);
  float* xyz = cloud.xyz().data();
  std::uint8_t* rgb = cloud.rgb().data();
  const float blend = float(options.blend_limit_m);
  const std::vector<SubCell> sub = sub_cells(u);
  std::size_t out = 0;
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    if (g.empty())
      continue;
    const std::size_t w = std::size_t(g.width);
    const LinkFrame& f = m.frames[l];
    const Eigen::Matrix3f rot = transforms[l].linear().cast<float>();
    const Eigen::Vector3f origin = (transforms[l] * f.origin_m.cast<double>()).cast<float>();
    const Eigen::Vector3f axis = rot * f.axis, e1 = rot * f.e1, e2 = rot * f.e2;
    const std::size_t sub_w = w * std::size_t(u);
    sub_column_directions(e1, e2, sub_w, s.dirs);
    const float dh = (g.h_max_m - g.h_min_m) / float(g.height * u);
    const AtlasBox& box = m.atlas.boxes[l];
    const int aw = m.atlas.width;
    const LinkRows link{box, aw, w, g.height, radius_m, colour, pixels};
    s.shown.resize(w + 1);
    if (u > 1)
      s.rows.resize(12 * (w + 2));                  // three slots (load_row_slots)
    int slot_row[3] = {INT_MIN, INT_MIN, INT_MIN};  // the row each slot of s.rows holds
    for (int j = 0; j < g.height; ++j) {
      const std::size_t row = pixel(box, aw, 0, j);
      // The shown columns of the row, gathered without a branch.
      std::size_t count = 0;
      for (std::size_t i = 0; i < w; ++i) {
        s.shown[count] = int(i);
        count += m.on[row + i];
      }
      if (count == 0)
        continue;
      if (u == 1) {
        const Eigen::Vector3f base = origin + (g.h_min_m + (float(j) + 0.5f) * dh) * axis;
        out = emit_cells(link, row, base, s.shown, count, s.dirs, xyz, rgb, out);
        continue;
      }
      // A neighbour blends in when it is shown and its surface is near this cell's (kHidden
      // never is); one that does not, and one beyond the first or last row, is replaced by the
      // cell itself.
      int slot_of[3];
      load_row_slots(link, j, slot_row, s.rows, slot_of);
      gather_neighbourhoods(s.rows, w + 2, slot_of, s.shown, count, s.near);
      blend_row(sub, s.near, count, blend, s.sub_radius, s.sub_rgb);
      // Out in the cloud's order: shown cells, each cell's sub-cells row by row.
      Eigen::Vector3f bases[4];
      for (int b = 0; b < u; ++b)
        bases[b] = origin + (g.h_min_m + (float(j * u + b) + 0.5f) * dh) * axis;
      for (std::size_t c = 0; c < count; ++c) {
        const std::size_t i = std::size_t(s.shown[c]);
        for (std::size_t q = 0; q < uu; ++q) {
          const SubCell& sc = sub[q];
          const float r = s.sub_radius[q * count + c];
          const std::size_t column = i * std::size_t(u) + std::size_t(sc.a);
          for (std::size_t d = 0; d < 3; ++d) {
            xyz[3 * out + d] = bases[sc.b][Eigen::Index(d)] + r * s.dirs[d * sub_w + column];
            rgb[3 * out + d] = std::uint8_t(s.sub_rgb[(3 * q + d) * count + c]);
          }
          ++out;
        }
      }
    }
  }
  cpu_ms = core::thread_cpu_ms() - start_ms;
}

}  // namespace ti::codec
