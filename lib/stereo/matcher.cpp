#include "matcher.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"

namespace ti::stereo {

namespace {

constexpr std::int16_t kInf = 0x3FFF;  // larger than any path cost; kInf + p2 fits int16
constexpr std::uint64_t kCensusMask = (std::uint64_t(1) << 48) - 1;  // census bits of a word
constexpr std::uint8_t kPadCost = 255;  // cost of the padding hypotheses, above any real one
constexpr int kMaxHypotheses = 512;

inline std::uint64_t* census_row(cv::Mat& m, int y) {
  return reinterpret_cast<std::uint64_t*>(m.ptr<double>(y));
}
inline const std::uint64_t* census_row(const cv::Mat& m, int y) {
  return reinterpret_cast<const std::uint64_t*>(m.ptr<double>(y));
}

// One step of a semi-global path: L = C + min(Lp[d], Lp[d-1] + p1, Lp[d+1] + p1, min Lp + p2)
// - min Lp. `prev` holds Lp with a kInf sentinel on each side (prev[0], prev[n + 1]).
inline std::int16_t path_step(const std::uint8_t* cost, const std::int16_t* prev,
                              std::int16_t prev_min, int n, std::int16_t p1, std::int16_t p2,
                              std::int16_t* out, std::int16_t* sum) {
  const std::int16_t jump = std::int16_t(prev_min + p2);
  std::int16_t m = kInf;
  for (int d = 0; d < n; ++d) {
    const std::int16_t a = prev[d + 1];
    const std::int16_t b = std::int16_t(std::min(prev[d], prev[d + 2]) + p1);
    const std::int16_t l = std::int16_t(cost[d] + std::min(std::min(a, b), jump) - prev_min);
    out[d + 1] = l;
    sum[d] = std::int16_t(sum[d] + l);
    m = std::min(m, l);
  }
  return m;
}

// Minimum of s[begin, end) (kInf when empty), in a form the compiler vectorises.
inline std::int16_t min_of(const std::int16_t* s, int begin, int end) {
  std::int16_t m = kInf;
  for (int k = std::max(begin, 0); k < end; ++k)
    m = std::min(m, s[k]);
  return m;
}

inline std::int16_t path_start(const std::uint8_t* cost, int n, std::int16_t* out,
                               std::int16_t* sum) {
  std::int16_t m = kInf;
  for (int d = 0; d < n; ++d) {
    const std::int16_t c = cost[d];
    out[d + 1] = c;
    sum[d] = std::int16_t(sum[d] + c);
    m = std::min(m, c);
  }
  return m;
}

}  // namespace

void census_transform(const cv::Mat& gray, int width, int height, const cv::Rect& roi,
                      cv::Mat& out) {
  CV_Assert(gray.type() == CV_8U && width % 2 == 1 && height % 2 == 1 && width * height <= 65);
  out.create(gray.size(), CV_64F);
  out.setTo(0);
  const int w = gray.cols, h = gray.rows, rx = width / 2, ry = height / 2;
  if (w < width || h < height)
    return;
  const int x0 = std::max(rx, roi.x), x1 = std::min(w - rx, roi.br().x);
  for (int y = std::max(ry, roi.y); y < std::min(h - ry, roi.br().y); ++y) {
    std::uint64_t* o = census_row(out, y);
    const std::uint8_t* c = gray.ptr<std::uint8_t>(y);
    for (int dy = -ry; dy <= ry; ++dy) {
      const std::uint8_t* r = gray.ptr<std::uint8_t>(y + dy);
      for (int dx = -rx; dx <= rx; ++dx) {
        if (dx == 0 && dy == 0)
          continue;
        const std::uint8_t* n = r + dx;
        for (int x = x0; x < x1; ++x)
          o[x] = (o[x] << 1) | std::uint64_t(n[x] < c[x]);
      }
    }
  }
}

TrinocularMatcher::TrinocularMatcher(const RectifiedGeometry& geometry,
                                     const MatcherOptions& options)
    : geometry_(geometry), options_(options) {
  const MatcherOptions& o = options_;
  if (!(o.min_depth_m > 0) || !(o.max_depth_m > o.min_depth_m))
    throw core::Error("depth range: need 0 < min-depth < max-depth (have " +
                      std::to_string(o.min_depth_m) + " and " + std::to_string(o.max_depth_m) +
                      " m)");
  if (!(o.step_px > 0.05 && o.step_px <= 4))
    throw core::Error("hypothesis step must be within (0.05, 4] pixels");
  if (o.census_width < 3 || o.census_height < 3 || o.census_width % 2 == 0 ||
      o.census_height % 2 == 0 || o.census_width * o.census_height > 49)
    throw core::Error("census window: odd width and height of at least 3, at most 49 pixels");
  if (o.paths != 4 && o.paths != 8)
    throw core::Error("SGM paths: 4 or 8");
  if (o.p1 < 0 || o.p2 < o.p1 || o.p2 > 2000)
    throw core::Error("SGM penalties: need 0 <= p1 <= p2 <= 2000");
  const double b = geometry_.max_baseline_px_m();
  if (!(b > 0) || !std::isfinite(b))
    throw core::Error("the triplet has no usable baseline");
  dw_ = o.step_px / b;
  // Start on a hypothesis where the longest baseline's shift is a whole number of steps, so
  // that camera's samples are exact.
  w0_ = std::floor(b / o.max_depth_m / o.step_px) * o.step_px / b;
  const double w1 = 1.0 / o.min_depth_m;
  // Checked before the conversion to int: a long enough baseline needs more than an int holds.
  const double count = std::ceil((w1 - w0_) / dw_) + 1;
  if (!(count <= kMaxHypotheses))
    throw core::Error("the depth range " + std::to_string(o.min_depth_m) + " to " +
                      std::to_string(o.max_depth_m) + " m needs " +
                      std::to_string(std::llround(std::min(count, 1e15))) +
                      " hypotheses for this baseline (at most " + std::to_string(kMaxHypotheses) +
                      "): raise min-depth or the step");
  const int n = int(count);
  inverse_depths_.resize(n);
  for (int k = 0; k < n; ++k)
    inverse_depths_[k] = w0_ + k * dw_;
  padded_ = (n + 7) / 8 * 8;
  for (int j = 1; j < kTripletSize; ++j) {
    shifts_[j].resize(n);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d s = geometry_.shift_px(j, inverse_depths_[k]);
      shifts_[j][k] = cv::Point(int(std::lround(s.x())), int(std::lround(s.y())));
      margin_ = std::max({margin_, std::abs(shifts_[j][k].x), std::abs(shifts_[j][k].y)});
    }
  }
}

// Long as one piece: the packed words and the cost loop that reads them, hot on every frame.
void TrinocularMatcher::compute_costs(const std::array<cv::Mat, kTripletSize>& foreground,
                                      const std::array<cv::Mat, kTripletSize>& valid) {
  const int n = hypotheses(), np = padded_;
  const int w = census_[0].cols, h = census_[0].rows;
  const std::int16_t half = std::int16_t(census_bits() / 2);
  const std::int16_t bg = std::int16_t(options_.background_penalty);
  const int trunc = options_.occlusion_truncation;
  const int ad_weight = options_.intensity_weight, ad_limit = options_.intensity_limit;
  // Cameras 1 and 2 as flat arrays of packed words covering the searched box grown by the
  // largest shift, so that every target is one load without bounds checks: census in bits 0-47,
  // intensity in bits 48-55, and in bits 56-57 what the pixel is: 0 foreground, 1 background,
  // 2 no information (outside the view, the census border or the image).
  // A shift longer than the image lands outside it from every pixel, as does the same shift cut
  // to one pixel more than the image: the margin need not exceed that.
  const int m = std::min(margin_, std::max(w, h) + 1);
  const int ox = box_.x - m, oy = box_.y - m;  // image position of the array's first word
  const int wp = box_.width + 2 * m, hp = box_.height + 2 * m;
  const int rx = options_.census_width / 2, ry = options_.census_height / 2;
  constexpr std::uint64_t kNone = std::uint64_t(2) << 56;
  std::array<std::vector<std::ptrdiff_t>, kTripletSize> offsets;
  const int y0 = std::max(ry, oy), y1 = std::min(h - ry, oy + hp);
  const int x0 = std::max(rx, ox), x1 = std::min(w - rx, ox + wp);
  for (int j = 1; j < kTripletSize; ++j) {
    targets_[j].assign(std::size_t(wp) * hp, kNone);
    for (int y = y0; y < y1; ++y) {
      const std::uint8_t* f = foreground[j].ptr<std::uint8_t>(y);
      const std::uint8_t* v = valid[j].ptr<std::uint8_t>(y);
      const std::uint8_t* im = (*images_)[j].ptr<std::uint8_t>(y);
      const std::uint64_t* c = census_row(census_[j], y);
      std::uint64_t* row = targets_[j].data() + std::size_t(y - oy) * wp - ox;
      for (int x = x0; x < x1; ++x) {
        const std::uint64_t what = v[x] ? (f[x] ? 0 : 1) : 2;
        row[x] = c[x] | (std::uint64_t(im[x]) << 48) | (what << 56);
      }
    }
    offsets[j].resize(std::size_t(n));
    for (int k = 0; k < n; ++k)
      offsets[j][k] = std::ptrdiff_t(std::clamp(shifts_[j][k].y, -m, m)) * wp +
                      std::clamp(shifts_[j][k].x, -m, m);
  }
  cost_.resize(std::size_t(box_.area()) * np);
  std::array<std::vector<std::int16_t>, kTripletSize> pair;
  for (int j = 1; j < kTripletSize; ++j)
    pair[j].resize(std::size_t(n));
  for (int y = box_.y; y < box_.br().y; ++y) {
    const std::uint8_t* mk = mask_.ptr<std::uint8_t>(y);
    const std::uint64_t* c0 = census_row(census_[0], y);
    const std::uint8_t* i0row = (*images_)[0].ptr<std::uint8_t>(y);
    for (int x = box_.x; x < box_.br().x; ++x) {
      if (!mk[x])
        continue;
      const std::uint64_t centre = c0[x];
      const int i0 = i0row[x];
      const std::size_t base = std::size_t(y - oy) * wp + std::size_t(x - ox);
      for (int j = 1; j < kTripletSize; ++j) {
        const std::uint64_t* word = targets_[j].data() + base;
        const std::ptrdiff_t* off = offsets[j].data();
        std::int16_t* out = pair[j].data();
        for (int k = 0; k < n; ++k) {
          const std::uint64_t t = word[off[k]];
          const int what = int(t >> 56);
          const int ad = std::min(std::abs(i0 - int((t >> 48) & 255)), ad_limit) * ad_weight >> 4;
          const int v = std::popcount((centre ^ t) & kCensusMask) + (what == 1 ? bg : 0) + ad;
          out[k] = std::int16_t(what == 2 ? half : v);
        }
      }
      std::uint8_t* c = &cost_[(std::size_t(y - box_.y) * box_.width + (x - box_.x)) * np];
      const std::int16_t* a = pair[1].data();
      const std::int16_t* b = pair[2].data();
      if (trunc > 0) {
        // A camera that sees something else (an occluder) costs at most `trunc` more than the
        // camera that sees the point.
        for (int k = 0; k < n; ++k) {
          const int lo = std::min(a[k], b[k]), hi = std::max(a[k], b[k]);
          c[k] = std::uint8_t(std::min(254, lo + std::min(hi, lo + trunc)));
        }
      } else {
        for (int k = 0; k < n; ++k)
          c[k] = std::uint8_t(std::min(254, a[k] + b[k]));
      }
      for (int k = n; k < np; ++k)
        c[k] = kPadCost;
    }
  }
}

void TrinocularMatcher::aggregate(const cv::Mat& reference) {
  const int np = padded_;
  const int bw = box_.width, bh = box_.height;
  sum_.assign(std::size_t(box_.area()) * np, 0);
  path_.resize(std::size_t(np + 2) * 2);
  const std::int16_t p1 = std::int16_t(options_.p1);
  const int p2base = options_.p2;
  auto p2_for = [&](int a, int b) {
    const int diff = std::abs(a - b);
    return std::int16_t(std::max(options_.p1 + 1, p2base * 16 / (16 + diff)));
  };
  // Runs one path over the pixels (x0 + i dx, y0 + i dy), i = 0..count-1.
  auto run = [&](int x0, int y0, int dx, int dy, int count) {
    std::int16_t* bufs[2] = {path_.data(), path_.data() + np + 2};
    for (std::int16_t* b : bufs) {
      b[0] = kInf;
      b[np + 1] = kInf;
    }
    bool have = false;
    std::int16_t prev_min = 0;
    int prev_intensity = 0;
    int cur = 0;
    for (int i = 0; i < count; ++i) {
      const int x = x0 + i * dx, y = y0 + i * dy;
      if (!mask_.at<std::uint8_t>(y, x)) {
        have = false;
        continue;
      }
      const std::size_t idx = (std::size_t(y - box_.y) * bw + (x - box_.x)) * np;
      const int intensity = reference.at<std::uint8_t>(y, x);
      std::int16_t* out = bufs[cur ^ 1];
      if (have)
        prev_min = path_step(&cost_[idx], bufs[cur], prev_min, np, p1,
                             p2_for(intensity, prev_intensity), out, &sum_[idx]);
      else
        prev_min = path_start(&cost_[idx], np, out, &sum_[idx]);
      cur ^= 1;
      have = true;
      prev_intensity = intensity;
    }
  };
  for (int y = box_.y; y < box_.br().y; ++y) {
    run(box_.x, y, 1, 0, bw);
    run(box_.br().x - 1, y, -1, 0, bw);
  }
  for (int x = box_.x; x < box_.br().x; ++x) {
    run(x, box_.y, 0, 1, bh);
    run(x, box_.br().y - 1, 0, -1, bh);
  }
  if (options_.paths < 8)
    return;
  // Diagonals: each starts on the top or bottom row, or on the left or right column.
  const int x0 = box_.x, y0 = box_.y, x1 = box_.br().x - 1, y1 = box_.br().y - 1;
  for (int dx : {1, -1}) {
    const int xs = dx > 0 ? x0 : x1;
    for (int x = x0; x <= x1; ++x) {
      const int reach = dx > 0 ? x1 - x + 1 : x - x0 + 1;
      run(x, y0, dx, 1, std::min(reach, bh));   // down from the top row
      run(x, y1, dx, -1, std::min(reach, bh));  // up from the bottom row
    }
    for (int y = y0 + 1; y <= y1; ++y)  // down from the side column
      run(xs, y, dx, 1, std::min(bw, y1 - y + 1));
    for (int y = y0; y < y1; ++y)  // up from the side column
      run(xs, y, dx, -1, std::min(bw, y - y0 + 1));
  }
}

// Long as one piece: the matcher's stages over the same maps and buffers, in one hot pass.
MatchStats TrinocularMatcher::match(const std::array<cv::Mat, kTripletSize>& images,
                                    const std::array<cv::Mat, kTripletSize>& foreground,
                                    const std::array<cv::Mat, kTripletSize>& valid,
                                    cv::Mat& result) {
  const int w = geometry_.width, h = geometry_.height;
  for (int j = 0; j < kTripletSize; ++j) {
    CV_Assert(images[j].type() == CV_8U && images[j].cols == w && images[j].rows == h);
    CV_Assert(foreground[j].type() == CV_8U && foreground[j].size() == images[j].size());
    CV_Assert(valid[j].type() == CV_8U && valid[j].size() == images[j].size());
  }
  MatchStats stats;
  stats.hypotheses = hypotheses();
  result.create(h, w, CV_32F);
  result.setTo(0);

  // Reference pixels to search: foreground, seen, and away from the census border.
  cv::bitwise_and(foreground[0], valid[0], mask_);
  const int rx = options_.census_width / 2, ry = options_.census_height / 2;
  if (w > 2 * rx && h > 2 * ry) {
    mask_.rowRange(0, ry).setTo(0);
    mask_.rowRange(h - ry, h).setTo(0);
    mask_.colRange(0, rx).setTo(0);
    mask_.colRange(w - rx, w).setTo(0);
  } else {
    mask_.setTo(0);
  }
  stats.foreground = cv::countNonZero(mask_);
  if (stats.foreground == 0)
    return stats;
  box_ = cv::boundingRect(mask_);

  // Census words where they are read: the searched box, and for cameras 1 and 2 that box grown
  // by the largest shift.
  const cv::Rect all(0, 0, w, h);
  const cv::Rect grown(box_.x - margin_, box_.y - margin_, box_.width + 2 * margin_,
                       box_.height + 2 * margin_);
  for (int j = 0; j < kTripletSize; ++j)
    census_transform(images[j], options_.census_width, options_.census_height,
                     (j == 0 ? box_ : grown) & all, census_[j]);
  images_ = &images;
  compute_costs(foreground, valid);
  aggregate(images[0]);

  const int n = hypotheses(), np = padded_;
  const int bw = box_.width;
  // Winner takes all, uniqueness, sub-pixel.
  cv::Mat& hyp = hypothesis_map_;  // 16 x hypothesis, -16 = none
  hyp.create(box_.size(), CV_16S);
  hyp.setTo(-16);
  std::vector<float>& subpixel = subpixel_;
  subpixel.assign(std::size_t(box_.area()), 0.0f);
  std::vector<std::int16_t>& winner = winner_;
  winner.assign(std::size_t(box_.area()), -1);
  for (int y = box_.y; y < box_.br().y; ++y)
    for (int x = box_.x; x < box_.br().x; ++x) {
      if (!mask_.at<std::uint8_t>(y, x))
        continue;
      const std::size_t i = std::size_t(y - box_.y) * bw + (x - box_.x);
      const std::int16_t* s = &sum_[i * np];
      const std::int16_t lowest = min_of(s, 0, n);
      const int best = int(std::find(s, s + n, lowest) - s);
      if (best == 0 || best == n - 1) {
        // The nearest or farthest hypothesis wins when the surface lies beyond the range: say
        // nothing rather than something wrong.
        ++stats.out_of_range;
        continue;
      }
      const int second = std::min(int(min_of(s, 0, best - 1)), int(min_of(s, best + 2, n)));
      if (second < kInf && second * 100 <= int(lowest) * (100 + options_.uniqueness_percent)) {
        ++stats.not_unique;
        continue;
      }
      float delta = 0;
      if (best > 0 && best < n - 1) {
        const float a = s[best - 1], b = s[best], c = s[best + 1];
        const float den = a - 2 * b + c;
        if (den > 0)
          delta = std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f);
      }
      winner[i] = std::int16_t(best);
      subpixel[i] = delta;
    }

  // Cross check from the second and third cameras' points of view: the pixel q that camera j
  // sees p at, matched back over all hypotheses (the reference pixels q - shift_j(k')), must
  // land on p's hypothesis to within one step.
  if (options_.cross_check) {
    const int bh = box_.height;
    for (int y = 0; y < bh; ++y)
      for (int x = 0; x < bw; ++x) {
        const std::size_t i = std::size_t(y) * bw + x;
        const int k = winner[i];
        if (k < 0)
          continue;
        bool checked = false, agrees = false;
        for (int j = 1; j < kTripletSize && !agrees; ++j) {
          const cv::Point* shift = shifts_[j].data();
          const int qx = x + shift[k].x, qy = y + shift[k].y;
          if (qx < 0 || qy < 0 || qx >= bw || qy >= bh)
            continue;
          checked = true;
          int best = k, best_cost = sum_[i * np + k];
          for (int kk = 0; kk < n; ++kk) {
            const int px = qx - shift[kk].x, py = qy - shift[kk].y;
            if (px < 0 || py < 0 || px >= bw || py >= bh ||
                !mask_.ptr<std::uint8_t>(py + box_.y)[px + box_.x])
              continue;
            const int c = sum_[(std::size_t(py) * bw + px) * np + kk];
            if (c < best_cost) {
              best_cost = c;
              best = kk;
            }
          }
          agrees = std::abs(best - k) <= 1;
        }
        if (checked && !agrees) {
          winner[i] = -1;
          ++stats.inconsistent;
        }
      }
  }

  int before = 0;
  for (int y = 0; y < box_.height; ++y)
    for (int x = 0; x < bw; ++x) {
      const std::size_t i = std::size_t(y) * bw + x;
      if (winner[i] >= 0) {
        hyp.at<std::int16_t>(y, x) = std::int16_t(std::lround((winner[i] + subpixel[i]) * 16));
        ++before;
      }
    }
  if (options_.speckle_size > 0) {
    const double area_scale = double(w) * h / (320.0 * 240.0);
    const int size = std::max(1, int(std::lround(options_.speckle_size * area_scale)));
    cv::filterSpeckles(hyp, -16, size, 2 * 16);
  }

  for (int y = 0; y < box_.height; ++y) {
    std::int16_t* hr = hyp.ptr<std::int16_t>(y);
    const std::uint8_t* m = mask_.ptr<std::uint8_t>(y + box_.y) + box_.x;
    if (options_.fill_holes) {
      // Background-side fill: each rejected pixel takes the smaller of the nearest valid
      // hypotheses to its left and right within the searched region.
      std::vector<std::int16_t> left(std::size_t(bw), -16);
      std::int16_t last = -16;
      for (int x = 0; x < bw; ++x) {
        if (!m[x])
          last = -16;
        else if (hr[x] >= 0)
          last = hr[x];
        left[x] = last;
      }
      last = -16;
      for (int x = bw - 1; x >= 0; --x) {
        if (!m[x]) {
          last = -16;
          continue;
        }
        if (hr[x] >= 0) {
          last = hr[x];
          continue;
        }
        const std::int16_t l = left[x];
        const std::int16_t v = l < 0 ? last : (last < 0 ? l : std::min(l, last));
        if (v >= 0) {
          hr[x] = v;
          ++stats.filled;
        }
      }
    }
  }
  if (options_.median) {
    // 3 x 3 median of the hypotheses where the pixel has one (no data counts as farthest).
    cv::Mat shifted, filtered;
    hyp.convertTo(shifted, CV_16U, 1, 16);
    cv::medianBlur(shifted, filtered, 3);
    for (int y = 0; y < box_.height; ++y) {
      std::int16_t* hr = hyp.ptr<std::int16_t>(y);
      const std::uint16_t* f = filtered.ptr<std::uint16_t>(y);
      for (int x = 0; x < bw; ++x)
        if (hr[x] >= 0 && f[x] >= 16)
          hr[x] = std::int16_t(f[x] - 16);
    }
  }
  for (int y = 0; y < box_.height; ++y) {
    const std::int16_t* hr = hyp.ptr<std::int16_t>(y);
    float* out = result.ptr<float>(y + box_.y) + box_.x;
    for (int x = 0; x < bw; ++x)
      if (hr[x] >= 0) {
        out[x] = float(inverse_depth(hr[x] / 16.0));
        ++stats.matched;
      }
  }
  stats.speckles = before + stats.filled - stats.matched;
  return stats;
}

}  // namespace ti::stereo
