#include "free_space.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "occupancy_grid.h"

namespace ti::skeleton {

namespace {

constexpr float kNone = std::numeric_limits<float>::infinity();
constexpr float kBoxMargin = 0.5f;  // the cache reaches this far beyond the points
constexpr std::size_t kMaxCells = std::size_t(1) << 23;  // coarser cells beyond this

}  // namespace

void check_free_space_options(const FreeSpaceOptions& o) {
  if (o.pixel_step < 1 || o.dilation < 0 || !(o.margin_m >= 0) || !(o.cell_m > 0))
    throw core::Error(
        "free space: invalid options (pixel step and cell size must be positive, dilation and "
        "margin not negative)");
}

FreeSpace::FreeSpace(std::vector<core::Camera> views, FreeSpaceOptions options)
    : options_(options) {
  check_free_space_options(options_);
  for (core::Camera& c : views) {
    if (c.width <= 0 || c.height <= 0)
      throw core::Error("free space: a view's camera has no image size");
    View v;
    v.r_inv = c.extrinsics.rotation.transpose().cast<float>();
    v.t_inv = -(v.r_inv * c.extrinsics.translation_m.cast<float>());
    v.fx = float(c.intrinsics.fx);
    v.fy = float(c.intrinsics.fy);
    v.cx = float(c.intrinsics.cx);
    v.cy = float(c.intrinsics.cy);
    v.distorted = !c.distortion.is_zero();
    v.cols = (c.width + options_.pixel_step - 1) / options_.pixel_step;
    v.rows = (c.height + options_.pixel_step - 1) / options_.pixel_step;
    v.camera = std::move(c);
    views_.push_back(std::move(v));
  }
}

int FreeSpace::pixel_of(const View& v, const Eigen::Vector3f& c, int step) {
  if (!(c.z() > 0))
    return -1;
  float x = c.x() / c.z(), y = c.y() / c.z();
  if (v.distorted) {
    const Eigen::Vector2d d = v.camera.distort_normalised({double(x), double(y)});
    x = float(d.x());
    y = float(d.y());
  }
  // Pixel centres are integers: pixel k covers [k - 0.5, k + 0.5).
  const float u = v.fx * x + v.cx + 0.5f, w = v.fy * y + v.cy + 0.5f;
  if (!(u >= 0 && w >= 0 && u < float(v.camera.width) && w < float(v.camera.height)))
    return -1;
  return (int(w) / step) * v.cols + int(u) / step;
}

void FreeSpace::build(std::span<const Eigen::Vector3f> points) {
  built_ = !views_.empty();
  cache_.clear();
  nx_ = ny_ = nz_ = 0;
  if (!built_)
    return;
  const int step = options_.pixel_step, d = options_.dilation;
  std::vector<float> raw;
  for (View& v : views_) {
    raw.assign(std::size_t(v.cols) * std::size_t(v.rows), kNone);
    for (const Eigen::Vector3f& p : points) {
      const Eigen::Vector3f c = v.r_inv * p + v.t_inv;
      const int i = pixel_of(v, c, step);
      if (i >= 0)
        raw[std::size_t(i)] = std::min(raw[std::size_t(i)], c.z());
    }
    // Each coarse pixel takes the nearest depth of those around it.
    v.near_m.assign(raw.size(), kNone);
    for (int y = 0; y < v.rows; ++y)
      for (int x = 0; x < v.cols; ++x) {
        float m = kNone;
        for (int yy = std::max(0, y - d); yy <= std::min(v.rows - 1, y + d); ++yy)
          for (int xx = std::max(0, x - d); xx <= std::min(v.cols - 1, x + d); ++xx)
            m = std::min(m, raw[std::size_t(yy) * std::size_t(v.cols) + std::size_t(xx)]);
        v.near_m[std::size_t(y) * std::size_t(v.cols) + std::size_t(x)] = m;
      }
  }
  // The cache's grid: the points' box and a margin for limbs placed beyond it.
  Eigen::Vector3f lo, hi;
  if (!finite_bounds(points, lo, hi))
    return;
  lo.array() -= kBoxMargin;
  hi.array() += kBoxMargin;
  float cell = float(options_.cell_m);
  const Eigen::Vector3f extent = hi - lo;
  auto count = [&](float c) {
    return double(std::ceil(extent.x() / c)) * double(std::ceil(extent.y() / c)) *
           double(std::ceil(extent.z() / c));
  };
  while (count(cell) > double(kMaxCells))
    cell *= 2;
  origin_ = lo;
  inv_cell_ = 1 / cell;
  nx_ = unsigned(std::ceil(extent.x() / cell));
  ny_ = unsigned(std::ceil(extent.y() / cell));
  nz_ = unsigned(std::ceil(extent.z() / cell));
  cache_.assign(std::size_t(nx_) * ny_ * nz_, 0);
}

bool FreeSpace::free_exact(const Eigen::Vector3f& p) const {
  if (!built_ || !p.allFinite())
    return false;
  const auto margin = float(options_.margin_m);
  for (const View& v : views_) {
    const Eigen::Vector3f c = v.r_inv * p + v.t_inv;
    const int i = pixel_of(v, c, options_.pixel_step);
    if (i < 0)
      continue;
    if (c.z() < v.near_m[std::size_t(i)] - margin)  // also when nothing is there (+inf)
      return true;
  }
  return false;
}

bool FreeSpace::free(const Eigen::Vector3f& p) {
  const Eigen::Vector3f c = (p - origin_) * inv_cell_;
  if (!(c.x() >= 0 && c.y() >= 0 && c.z() >= 0))
    return free_exact(p);
  const auto x = unsigned(c.x()), y = unsigned(c.y()), z = unsigned(c.z());
  if (x >= nx_ || y >= ny_ || z >= nz_)
    return free_exact(p);
  std::uint8_t& s = cache_[(std::size_t(z) * ny_ + y) * nx_ + x];
  if (s == 0) {
    const Eigen::Vector3f centre = origin_ + (Eigen::Vector3f(float(x), float(y), float(z)) +
                                              Eigen::Vector3f::Constant(0.5f)) /
                                                 inv_cell_;
    s = free_exact(centre) ? 1 : 2;
  }
  return s == 1;
}

}  // namespace ti::skeleton
