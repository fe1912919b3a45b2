#include "splat_renderer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/number_list.h"

namespace ti::render {
namespace {

constexpr double kNear = 0.01;  // points nearer than this to the eye are not drawn
constexpr int kMaxSize = 16384;

// The first of the `side` pixels whose centres (x + 0.5) lie in [u - side / 2, u + side / 2).
int first_pixel(double u, int side) {
  return int(std::ceil(u - 0.5 * (side + 1)));
}

// Fills the square of edge `side` pixels around (u, v) with `c` where `z` is nearer.
void splat(Image& im, double u, double v, int side, float z, const std::uint8_t* c) {
  const int x0 = first_pixel(u, side), y0 = first_pixel(v, side);
  const int xa = std::max(x0, 0), xb = std::min(x0 + side, im.width);
  const int ya = std::max(y0, 0), yb = std::min(y0 + side, im.height);
  for (int y = ya; y < yb; ++y) {
    const std::size_t row = std::size_t(y) * std::size_t(im.width);
    for (int x = xa; x < xb; ++x) {
      const std::size_t i = row + std::size_t(x);
      if (z < im.depth_m[i]) {
        im.depth_m[i] = z;
        im.rgb[3 * i] = c[0];
        im.rgb[3 * i + 1] = c[1];
        im.rgb[3 * i + 2] = c[2];
      }
    }
  }
}

// Fills the square of edge `side` around (u, v) with `c`, depth untouched.
void stamp(Image& im, double u, double v, int side, core::Rgb8 c) {
  const int x0 = first_pixel(u, side), y0 = first_pixel(v, side);
  for (int y = std::max(y0, 0); y < std::min(y0 + side, im.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x0 + side, im.width); ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(im.width) + std::size_t(x);
      im.rgb[3 * i] = c.r;
      im.rgb[3 * i + 1] = c.g;
      im.rgb[3 * i + 2] = c.b;
      im.depth_m[i] = 0;  // covered, in front of everything
    }
}

// Clips the segment a-b to the box [lo, hi] (Liang-Barsky); false when nothing of it is inside.
bool clip_segment(Eigen::Vector2d& a, Eigen::Vector2d& b, const Eigen::Vector2d& lo,
                  const Eigen::Vector2d& hi) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d d = b - a;
  for (int k = 0; k < 2; ++k) {
    for (const double sign : {-1.0, 1.0}) {
      const double p = sign * d[k];
      const double q = sign > 0 ? hi[k] - a[k] : a[k] - lo[k];
      if (p == 0) {
        if (q < 0)
          return false;
        continue;
      }
      const double t = q / p;
      if (p < 0)
        t0 = std::max(t0, t);
      else
        t1 = std::min(t1, t);
      if (t0 > t1)
        return false;
    }
  }
  const Eigen::Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}

}  // namespace

void validate(const RenderSettings& s) {
  if (s.width <= 0 || s.height <= 0 || s.width > kMaxSize || s.height > kMaxSize)
    throw core::Error("render: the image size must be between 1x1 and 16384x16384, not " +
                      std::to_string(s.width) + "x" + std::to_string(s.height));
  if (!(s.point_spacing_m >= 0) || !std::isfinite(s.point_spacing_m))
    throw core::Error(
        "render: the point spacing must be 0 (estimate) or a positive number of "
        "metres");
  if (!(s.splat_scale > 0) || !std::isfinite(s.splat_scale))
    throw core::Error("render: the splat scale must be a positive number");
  if (s.max_splat_px < 1)
    throw core::Error("render: the largest splat must be at least 1 pixel");
}

std::size_t Image::covered_pixels() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < depth_m.size(); ++i)
    n += covered(i);
  return n;
}

double estimate_point_spacing(const core::PointCloud& cloud) {
  // A sample of at most about 20,000 points: its spacing is sqrt(step) times the cloud's.
  const std::size_t n = cloud.size();
  const std::size_t step = std::max<std::size_t>(1, n / 20000);
  constexpr double kCell = 0.04;
  // A plane of area A cuts about 1.5 A / c^2 cells of edge c (the mean of |nx| + |ny| + |nz|
  // over directions is 3/2).
  constexpr double kCellsPerArea = 1.5;
  std::vector<std::uint64_t> keys;
  keys.reserve(n / step + 1);
  for (std::size_t i = 0; i < n; i += step) {
    const Eigen::Vector3f p = cloud.position(i);
    if (!p.allFinite() || (p.array().abs() > 1e5f).any())
      continue;
    const auto key = [](float x) {
      return std::uint64_t(std::int64_t(std::floor(x / kCell)) + (1 << 20)) & 0x1fffff;
    };
    keys.push_back(key(p.x()) << 42 | key(p.y()) << 21 | key(p.z()));
  }
  if (keys.size() < 8)
    return 0;
  const double sampled = double(keys.size());
  std::sort(keys.begin(), keys.end());
  const double cells = double(std::unique(keys.begin(), keys.end()) - keys.begin());
  const double sample_spacing = kCell * std::sqrt(cells / (kCellsPerArea * sampled));
  return sample_spacing / std::sqrt(double(step));
}

RenderStats render_cloud(const core::PointCloud& cloud, const ViewCamera& camera,
                         const RenderSettings& settings, Image& out) {
  validate(settings);
  const Projector proj(camera, settings.width, settings.height);
  out.width = settings.width;
  out.height = settings.height;
  const std::size_t pixels = std::size_t(out.width) * std::size_t(out.height);
  out.rgb.resize(3 * pixels);
  for (std::size_t i = 0; i < pixels; ++i) {
    out.rgb[3 * i] = settings.background.r;
    out.rgb[3 * i + 1] = settings.background.g;
    out.rgb[3 * i + 2] = settings.background.b;
  }
  out.depth_m.assign(pixels, std::numeric_limits<float>::infinity());
  RenderStats st;
  st.spacing_m =
      settings.point_spacing_m > 0 ? settings.point_spacing_m : estimate_point_spacing(cloud);
  // Splat edge = size_px / z, in pixels, before rounding.
  const double size_px = settings.splat_scale * proj.focal_px() * st.spacing_m;
  st.splat_px_at_target =
      int(std::lround(std::clamp(size_px / camera.distance_m, 1.0, double(settings.max_splat_px))));
  const std::span<const float> xyz = cloud.xyz();
  const std::span<const std::uint8_t> rgb = cloud.rgb();
  const double w = out.width, h = out.height;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (!p.allFinite())
      continue;
    const Eigen::Vector3d c = proj.to_camera(p);
    if (!(c.z() > kNear))
      continue;
    const Eigen::Vector2d px = proj.to_pixel(c);
    const int side =
        int(std::lround(std::clamp(size_px / c.z(), 1.0, double(settings.max_splat_px))));
    const double half = 0.5 * side;
    if (px.x() + half <= 0 || px.y() + half <= 0 || px.x() - half >= w || px.y() - half >= h)
      continue;
    splat(out, px.x(), px.y(), side, float(c.z()), &rgb[3 * i]);
    ++st.drawn;
  }
  return st;
}

void draw_skeleton(std::span<const Segment> bones, const ViewCamera& camera, core::Rgb8 colour,
                   int line_px, Image& image) {
  if (image.width <= 0 || image.height <= 0 || bones.empty())
    return;
  const Projector proj(camera, image.width, image.height);
  const int width = std::max(1, line_px);
  for (const Segment& s : bones) {
    Eigen::Vector3d a = proj.to_camera(s.a), b = proj.to_camera(s.b);
    if (!a.allFinite() || !b.allFinite() || (a.z() <= kNear && b.z() <= kNear))
      continue;
    // Clip to the near plane.
    if (a.z() <= kNear)
      a = b + (a - b) * ((b.z() - kNear) / (b.z() - a.z()));
    else if (b.z() <= kNear)
      b = a + (b - a) * ((a.z() - kNear) / (a.z() - b.z()));
    const Eigen::Vector2d ends[2] = {proj.to_pixel(a), proj.to_pixel(b)};
    // Only the part within the image (and a margin for the line's width) is stepped through: a
    // bone that reaches just in front of the eye projects millions of pixels away.
    Eigen::Vector2d pa = ends[0], pb = ends[1];
    const Eigen::Vector2d margin = Eigen::Vector2d::Constant(2.0 * width);
    if (clip_segment(pa, pb, -margin, Eigen::Vector2d(image.width, image.height) + margin)) {
      const int steps = std::max(1, int(std::ceil(2 * (pb - pa).norm())));
      for (int k = 0; k <= steps; ++k) {
        const Eigen::Vector2d q = pa + (pb - pa) * (double(k) / steps);
        stamp(image, q.x(), q.y(), width, colour);
      }
    }
    // The joints, when they are in front of the camera and near the image.
    for (int e = 0; e < 2; ++e) {
      const Eigen::Vector3d& w = e ? s.b : s.a;
      const Eigen::Vector2d& q = ends[e];
      if (proj.to_camera(w).z() > kNear && q.x() > -margin.x() &&
          q.x() < image.width + margin.x() && q.y() > -margin.y() &&
          q.y() < image.height + margin.y())
        stamp(image, q.x(), q.y(), 2 * width, colour);
    }
  }
}

std::vector<Segment> skeleton_bones(const core::Skeleton& skeleton,
                                    std::span<const Eigen::Isometry3d> transforms) {
  if (transforms.size() != skeleton.links.size())
    throw core::Error("skeleton overlay: " + std::to_string(transforms.size()) +
                      " transforms for " + std::to_string(skeleton.links.size()) + " links");
  std::vector<Segment> bones;
  bones.reserve(skeleton.links.size());
  for (std::size_t l = 0; l < skeleton.links.size(); ++l)
    bones.push_back({transforms[l] * skeleton.links[l].joint_rest_m,
                     transforms[l] * skeleton.links[l].tip_rest_m});
  return bones;
}

RenderStats render_tiled(const core::PointCloud& cloud, const ViewCamera& base,
                         const RenderSettings& settings, Image& out,
                         std::span<const Overlay> overlays, int line_px) {
  validate(settings);
  if (settings.width < 3 || settings.height < 2)
    throw core::Error("render: six tiles need an image of at least 3x2 pixels, not " +
                      std::to_string(settings.width) + "x" + std::to_string(settings.height));
  out.width = settings.width;
  out.height = settings.height;
  const std::size_t pixels = std::size_t(out.width) * std::size_t(out.height);
  out.rgb.resize(3 * pixels);
  out.depth_m.assign(pixels, std::numeric_limits<float>::infinity());
  const auto views = six_views(base);
  const int tw = settings.width / 3, th = settings.height / 2;
  RenderStats total;
  Image tile;
  for (int v = 0; v < 6; ++v) {
    const int col = v % 3, row = v / 3;
    RenderSettings s = settings;
    s.width = col == 2 ? settings.width - 2 * tw : tw;
    s.height = row == 1 ? settings.height - th : th;
    if (s.point_spacing_m <= 0 && total.spacing_m > 0)
      s.point_spacing_m = total.spacing_m;  // estimated once, for the first tile
    const RenderStats st = render_cloud(cloud, views[v], s, tile);
    for (const Overlay& o : overlays)
      draw_skeleton(o.bones, views[v], o.colour, line_px, tile);
    if (v == 0) {
      total.spacing_m = st.spacing_m;
      total.splat_px_at_target = st.splat_px_at_target;
    }
    total.drawn += st.drawn;
    for (int y = 0; y < tile.height; ++y) {
      const std::size_t src = std::size_t(y) * std::size_t(tile.width);
      const std::size_t dst =
          std::size_t(row * th + y) * std::size_t(out.width) + std::size_t(col * tw);
      std::copy_n(&tile.rgb[3 * src], 3 * std::size_t(tile.width), &out.rgb[3 * dst]);
      std::copy_n(&tile.depth_m[src], std::size_t(tile.width), &out.depth_m[dst]);
    }
  }
  return total;
}

Eigen::Vector3d parse_point(const std::string& text) {
  const std::vector<double> v = core::parse_number_list(text, 3, "point", "x,y,z in metres");
  return {v[0], v[1], v[2]};
}

}  // namespace ti::render
