#include "link_grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ti::codec {
namespace {

int round_up(int v, int to) {
  return (v + to - 1) / to * to;
}

}  // namespace

LinkFrame link_frame(const core::Link& link) {
  LinkFrame f;
  f.origin_m = link.joint_rest_m.cast<float>();
  f.axis = (link.tip_rest_m - link.joint_rest_m).normalized().cast<float>();
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(f.axis[k]) < std::abs(f.axis[best]))
      best = k;
  const Eigen::Vector3f e = Eigen::Vector3f::Unit(best);
  f.e1 = (e - e.dot(f.axis) * f.axis).normalized();
  f.e2 = f.axis.cross(f.e1);
  return f;
}

GridShape grid_shape(std::size_t points, double radius_m, float h_min_m, float h_max_m,
                     double cells_per_point) {
  GridShape g;
  if (points == 0)
    return g;
  const double r = std::max(radius_m, 1e-3);
  const double length = std::max(double(h_max_m) - double(h_min_m), 1e-3);
  const double s = std::sqrt(cells_per_point * double(points) / (2 * M_PI * r * length));
  g.width = std::clamp(int(std::lround(2 * M_PI * r * s)), 1, kMaxGridSide);
  g.height = std::clamp(int(std::lround(length * s)), 1, kMaxGridSide);
  g.h_min_m = h_min_m;
  g.h_max_m = h_max_m;
  return g;
}

int scaled_side(int side, int level) {
  if (side <= 0)
    return 0;
  const double f = std::sqrt(std::clamp(level, 1, 100) / 100.0);
  return std::clamp(int(std::lround(side * f)), 1, side);
}

AtlasLayout pack_atlas(std::span<const Eigen::Vector2i> sizes) {
  AtlasLayout a;
  a.boxes.resize(sizes.size());
  std::vector<int> order;
  long long area = 0;
  int widest = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i].x() <= 0 || sizes[i].y() <= 0)
      continue;
    order.push_back(int(i));
    const int w = round_up(sizes[i].x(), kAtlasAlign), h = round_up(sizes[i].y(), kAtlasAlign);
    area += (long long)w * h;
    widest = std::max(widest, w);
  }
  if (order.empty())
    return a;
  std::stable_sort(order.begin(), order.end(), [&](int p, int q) {
    return sizes[std::size_t(p)].y() > sizes[std::size_t(q)].y();
  });
  // Boxes of the same rounded height sort by their exact height first; shelves use the rounded.
  a.width = std::max(widest, round_up(int(std::ceil(std::sqrt(double(area)))), kAtlasAlign));
  int x = 0, y = 0, shelf = 0;
  for (const int i : order) {
    const int w = round_up(sizes[std::size_t(i)].x(), kAtlasAlign);
    const int h = round_up(sizes[std::size_t(i)].y(), kAtlasAlign);
    if (x + w > a.width) {
      y += shelf;
      x = 0;
      shelf = 0;
    }
    a.boxes[std::size_t(i)] = {x, y, sizes[std::size_t(i)].x(), sizes[std::size_t(i)].y()};
    x += w;
    shelf = std::max(shelf, h);
  }
  a.height = y + shelf;
  return a;
}

// Long as one piece: per box the rows, then the empty rows, then the padding, on shared buffers.
template <typename T>
void fill_empty_cells(const AtlasLayout& atlas, std::span<const std::uint8_t> mask,
                      std::span<T> image, int channels, bool pad) {
  const std::size_t stride = std::size_t(atlas.width);
  const auto c = std::size_t(channels);
  std::vector<int> left, right;
  std::vector<std::uint8_t> row_filled;
  for (const AtlasBox& b : atlas.boxes) {
    if (b.width == 0)
      continue;
    const int w = b.width, h = b.height;
    left.assign(std::size_t(w), -1);
    right.assign(std::size_t(w), -1);
    row_filled.assign(std::size_t(h), 0);
    for (int j = 0; j < h; ++j) {
      const std::size_t row = (std::size_t(b.y) + std::size_t(j)) * stride + std::size_t(b.x);
      const std::uint8_t* m = mask.data() + row;
      int first = -1;
      for (int i = 0; i < w && first < 0; ++i)
        if (m[i])
          first = i;
      if (first < 0)
        continue;
      row_filled[std::size_t(j)] = 1;
      // Nearest filled cell to the left and to the right, cyclically.
      int last = first;
      for (int k = 1; k <= w; ++k) {
        const int i = (first + k) % w;
        if (m[i])
          last = i;
        left[std::size_t(i)] = last;
      }
      last = first;
      for (int k = 1; k <= w; ++k) {
        const int i = ((first - k) % w + w) % w;
        if (m[i])
          last = i;
        right[std::size_t(i)] = last;
      }
      T* px = image.data() + row * c;
      for (int i = 0; i < w; ++i) {
        if (m[i])
          continue;
        const int l = left[std::size_t(i)], r = right[std::size_t(i)];
        const int dl = ((i - l) % w + w) % w, dr = ((r - i) % w + w) % w;
        const int src = dl <= dr ? l : r;
        std::copy_n(px + std::size_t(src) * c, c, px + std::size_t(i) * c);
      }
    }
    const bool any = std::any_of(row_filled.begin(), row_filled.end(), [](auto v) { return v; });
    if (any) {
      for (int j = 0; j < h; ++j) {
        if (row_filled[std::size_t(j)])
          continue;
        int src = -1;
        for (int d = 1; src < 0; ++d) {
          if (j - d >= 0 && row_filled[std::size_t(j - d)])
            src = j - d;
          else if (j + d < h && row_filled[std::size_t(j + d)])
            src = j + d;
        }
        T* base = image.data() + std::size_t(b.x) * c;
        std::copy_n(base + (std::size_t(b.y) + std::size_t(src)) * stride * c, std::size_t(w) * c,
                    base + (std::size_t(b.y) + std::size_t(j)) * stride * c);
      }
    }
    if (!pad)
      continue;
    const int bw = std::min(round_up(w, kAtlasAlign), atlas.width - b.x);
    const int bh = std::min(round_up(h, kAtlasAlign), atlas.height - b.y);
    for (int j = 0; j < bh; ++j) {
      T* px =
          image.data() +
          ((std::size_t(b.y) + std::size_t(std::min(j, h - 1))) * stride + std::size_t(b.x)) * c;
      T* out = image.data() + ((std::size_t(b.y) + std::size_t(j)) * stride + std::size_t(b.x)) * c;
      if (j >= h)
        std::copy_n(px, std::size_t(w) * c, out);
      for (int i = w; i < bw; ++i)
        std::copy_n(out + std::size_t(w - 1) * c, c, out + std::size_t(i) * c);
    }
  }
}

template void fill_empty_cells<std::uint8_t>(const AtlasLayout&, std::span<const std::uint8_t>,
                                             std::span<std::uint8_t>, int, bool);
template void fill_empty_cells<std::uint16_t>(const AtlasLayout&, std::span<const std::uint8_t>,
                                              std::span<std::uint16_t>, int, bool);

void close_mask(const AtlasLayout& atlas, std::span<std::uint8_t> mask, int iterations) {
  const std::size_t stride = std::size_t(atlas.width);
  std::vector<std::uint8_t> box, across;
  // One pass of a 3 x 3 maximum (dilate) or minimum (erode) over a box held in `box`.
  const auto pass = [&](int w, int h, bool dilate) {
    const auto pick = [dilate](std::uint8_t a, std::uint8_t b) {
      return dilate ? std::max(a, b) : std::min(a, b);
    };
    across.resize(box.size());
    for (int j = 0; j < h; ++j) {
      const std::uint8_t* row = &box[std::size_t(j) * std::size_t(w)];
      std::uint8_t* out = &across[std::size_t(j) * std::size_t(w)];
      for (int i = 0; i < w; ++i)
        out[i] = pick(pick(row[(i + w - 1) % w], row[i]), row[(i + 1) % w]);
    }
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        std::uint8_t v = across[std::size_t(j) * std::size_t(w) + std::size_t(i)];
        if (j > 0)
          v = pick(v, across[std::size_t(j - 1) * std::size_t(w) + std::size_t(i)]);
        if (j + 1 < h)
          v = pick(v, across[std::size_t(j + 1) * std::size_t(w) + std::size_t(i)]);
        box[std::size_t(j) * std::size_t(w) + std::size_t(i)] = v;
      }
  };
  for (const AtlasBox& b : atlas.boxes) {
    if (b.width == 0 || b.height == 0 || iterations <= 0)
      continue;
    box.resize(std::size_t(b.width) * std::size_t(b.height));
    for (int j = 0; j < b.height; ++j)
      for (int i = 0; i < b.width; ++i)
        box[std::size_t(j) * std::size_t(b.width) + std::size_t(i)] =
            mask[std::size_t(b.y + j) * stride + std::size_t(b.x + i)] ? 1 : 0;
    for (int k = 0; k < iterations; ++k)
      pass(b.width, b.height, true);
    for (int k = 0; k < iterations; ++k)
      pass(b.width, b.height, false);
    for (int j = 0; j < b.height; ++j)
      for (int i = 0; i < b.width; ++i)
        mask[std::size_t(b.y + j) * stride + std::size_t(b.x + i)] =
            box[std::size_t(j) * std::size_t(b.width) + std::size_t(i)];
  }
}

void smooth_cells(const AtlasLayout& atlas, std::span<const std::uint32_t> weight,
                  std::span<float> values, int radius) {
  if (radius <= 0)
    return;
  const std::size_t stride = std::size_t(atlas.width);
  std::vector<float> kernel;
  for (int d = -radius; d <= radius; ++d)
    kernel.push_back(std::exp(-float(d * d) / float(radius * radius)));
  // Normalised convolution: the weighted values and the weights, each blurred along the rows
  // (wrapping round) and then down the columns (cut at the first and last rows).
  std::vector<float> wv, ww, tv, tw, pv, pw, sv, sw;
  for (const AtlasBox& b : atlas.boxes) {
    if (b.width == 0 || b.height == 0)
      continue;
    const std::size_t w = std::size_t(b.width), n = w * std::size_t(b.height);
    wv.assign(n, 0);
    ww.assign(n, 0);
    tv.assign(n, 0);
    tw.assign(n, 0);
    for (int j = 0; j < b.height; ++j)
      for (int i = 0; i < b.width; ++i) {
        const std::size_t k = std::size_t(b.y + j) * stride + std::size_t(b.x + i);
        const std::size_t q = std::size_t(j) * w + std::size_t(i);
        ww[q] = float(weight[k]);
        wv[q] = ww[q] * (weight[k] ? values[k] : 0.0f);
      }
    // Along the rows, through a copy of each row wrapped round by `radius` cells on both sides.
    const std::size_t r = std::size_t(radius);
    pv.resize(w + 2 * r);
    pw.resize(w + 2 * r);
    for (int j = 0; j < b.height; ++j) {
      const std::size_t row = std::size_t(j) * w;
      for (std::size_t q = 0; q < w + 2 * r; ++q) {
        const std::size_t from = row + (q + w * (r / w + 1) - r) % w;
        pv[q] = wv[from];
        pw[q] = ww[from];
      }
      // Tap after tap over the whole row, so that the loops run over contiguous cells.
      float* __restrict ov = &tv[row];
      float* __restrict ow = &tw[row];
      for (std::size_t d = 0; d <= 2 * r; ++d) {
        const float c = kernel[d];
        const float* __restrict iv = &pv[d];
        const float* __restrict iw = &pw[d];
        for (std::size_t i = 0; i < w; ++i) {
          ov[i] += c * iv[i];
          ow[i] += c * iw[i];
        }
      }
    }
    // Down the columns, row after row.
    sv.resize(w);
    sw.resize(w);
    for (int j = 0; j < b.height; ++j) {
      std::fill(sv.begin(), sv.end(), 0.0f);
      std::fill(sw.begin(), sw.end(), 0.0f);
      for (int d = std::max(-radius, -j); d <= std::min(radius, b.height - 1 - j); ++d) {
        const float c = kernel[std::size_t(d + radius)];
        const float* __restrict iv = &tv[std::size_t(j + d) * w];
        const float* __restrict iw = &tw[std::size_t(j + d) * w];
        for (std::size_t i = 0; i < w; ++i) {
          sv[i] += c * iv[i];
          sw[i] += c * iw[i];
        }
      }
      const std::size_t k0 = std::size_t(b.y + j) * stride + std::size_t(b.x);
      for (std::size_t i = 0; i < w; ++i)
        if (weight[k0 + i])
          values[k0 + i] = sv[i] / sw[i];
    }
  }
}

}  // namespace ti::codec
