#include "skel_codec.h"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <string>

#include "core/cpu_time.h"
#include "core/error.h"

namespace ti::codec {
namespace {

constexpr std::size_t kMaxAtlasPixels = 16u << 20;
// Cells of all grids together (a performer needs about 150,000): bounds what a frame can make the
// decoder allocate.
constexpr std::size_t kMaxGridCells = 1u << 20;
constexpr std::uint8_t kResidualZero = 128;
// A link with fewer points in a key frame gets no grid; a delta frame in which such a link holds
// kRefreshPoints points becomes a key frame.
constexpr std::size_t kMinGridPoints = 20;
constexpr std::size_t kRefreshPoints = 100;

// Fine-to-coarse cell maps of the grids at one residual level, and the coarse grids' atlas.
struct LevelMap {
  int level = 0;
  AtlasLayout atlas;
  std::vector<std::vector<int>> cols, rows;  // per link: fine column / row -> coarse
  std::vector<std::size_t> block_start;      // per link: its first coarse cell in link order
  std::vector<int> block_width;              // per link: coarse columns
  std::size_t blocks = 0;                    // coarse cells of all links
  std::vector<std::uint8_t> model_any;       // per block: some cell of it is filled in the model

  // Index in link order of the coarse cell holding fine cell (i, j) of link l.
  std::size_t block(std::size_t l, int i, int j) const {
    return block_start[l] + std::size_t(rows[l][std::size_t(j)]) * std::size_t(block_width[l]) +
           std::size_t(cols[l][std::size_t(i)]);
  }
};

std::size_t pixel(const AtlasBox& b, int width, int i, int j) {
  return (std::size_t(b.y) + std::size_t(j)) * std::size_t(width) + std::size_t(b.x) +
         std::size_t(i);
}

LevelMap make_level_map(const SkelModel& m, int level) {
  LevelMap map;
  map.level = level;
  std::vector<Eigen::Vector2i> sizes(m.shapes.size(), Eigen::Vector2i::Zero());
  map.cols.resize(m.shapes.size());
  map.rows.resize(m.shapes.size());
  map.block_start.assign(m.shapes.size(), 0);
  map.block_width.assign(m.shapes.size(), 0);
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    map.block_start[l] = map.blocks;
    if (g.empty())
      continue;
    const int w = scaled_side(g.width, level), h = scaled_side(g.height, level);
    sizes[l] = {w, h};
    map.block_width[l] = w;
    map.blocks += std::size_t(w) * std::size_t(h);
    map.cols[l].resize(std::size_t(g.width));
    for (int i = 0; i < g.width; ++i)
      map.cols[l][std::size_t(i)] = int((long long)i * w / g.width);
    map.rows[l].resize(std::size_t(g.height));
    for (int j = 0; j < g.height; ++j)
      map.rows[l][std::size_t(j)] = int((long long)j * h / g.height);
  }
  map.atlas = pack_atlas(sizes);
  map.model_any.assign(map.blocks, 0);
  if (!m.occupied.empty())
    for (std::size_t l = 0; l < m.shapes.size(); ++l)
      for (int j = 0; j < m.shapes[l].height; ++j)
        for (int i = 0; i < m.shapes[l].width; ++i)
          map.model_any[map.block(l, i, j)] |=
              m.occupied[pixel(m.atlas.boxes[l], m.atlas.width, i, j)];
  return map;
}

// The model's state once its occupancy (m.occupied), radius (m.state_radius) and interleaved
// colour (m.state_colour) are decoded (both ends).
void finish_model(SkelModel& m) {
  m.cells = std::size_t(std::count(m.occupied.begin(), m.occupied.end(), std::uint8_t(1)));
  // The colour state in planes, which the reconstruction reads row by row.
  const std::size_t pixels = m.occupied.size();
  std::vector<std::uint8_t> planes(m.state_colour.size());
  for (std::size_t k = 0; k < pixels; ++k)
    for (std::size_t ch = 0; ch < 3; ++ch)
      planes[ch * pixels + k] = m.state_colour[3 * k + ch];
  m.state_colour = std::move(planes);
  m.on = m.occupied;
  m.blocks_level = 0;
  m.blocks.clear();
}

// The atlas pixels that are grid cells (1) and those that are padding or no grid (0).
std::vector<std::uint8_t> grid_cells(const SkelModel& m) {
  std::vector<std::uint8_t> inside(m.atlas.pixels(), 0);
  for (std::size_t l = 0; l < m.shapes.size(); ++l)
    for (int j = 0; j < m.shapes[l].height; ++j)
      std::fill_n(inside.begin() + std::ptrdiff_t(pixel(m.atlas.boxes[l], m.atlas.width, 0, j)),
                  m.shapes[l].width, std::uint8_t(1));
  return inside;
}

// The model radius of a cell from its code in the radius image: base + (code - 128) x step, in
// kRadiusStep units, within 1..65535.
std::uint16_t model_radius(int base, int code, int step) {
  return std::uint16_t(std::clamp(base + (code - int(kResidualZero)) * step, 1, 65535));
}

// The state radius of every grid cell from the decoded radius image's codes (both ends).
void set_model_radius(SkelModel& m, std::span<const std::uint8_t> codes, int step) {
  for (std::size_t l = 0; l < m.shapes.size(); ++l)
    for (int j = 0; j < m.shapes[l].height; ++j)
      for (int i = 0; i < m.shapes[l].width; ++i) {
        const std::size_t k = pixel(m.atlas.boxes[l], m.atlas.width, i, j);
        m.state_radius[k] = model_radius(m.radius_base[l], codes[k], step);
      }
}

// The blocks the last delta frame said were filled, or the model's when it had none at `level`
// (the prediction of this frame's blocks).
std::vector<std::uint8_t> previous_blocks(const SkelModel& m, const LevelMap& om) {
  return m.blocks_level == om.level ? m.blocks : om.model_any;
}

// A frame's occupancy: a cell is shown when its block is filled now and the cell is filled in
// the model, or the model has nothing in that block (newly seen surface).
void apply_occupancy(SkelModel& m, const LevelMap& om, std::vector<std::uint8_t> now) {
  // Through plain pointers: stores to bytes could alias the vectors' own members.
  const std::uint8_t* __restrict any = om.model_any.data();
  const std::uint8_t* __restrict filled = m.occupied.data();
  const std::uint8_t* __restrict blocks = now.data();
  std::uint8_t* __restrict on = m.on.data();
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    const int* __restrict cols = om.cols[l].data();
    for (int j = 0; j < g.height; ++j) {
      const std::size_t block_row = om.block_start[l] + std::size_t(om.rows[l][std::size_t(j)]) *
                                                            std::size_t(om.block_width[l]);
      const std::size_t row = pixel(m.atlas.boxes[l], m.atlas.width, 0, j);
      for (int i = 0; i < g.width; ++i) {
        const std::size_t b = block_row + std::size_t(cols[i]), k = row + std::size_t(i);
        on[k] = blocks[b] & (filled[k] | (any[b] ^ 1));
      }
    }
  }
  m.blocks = std::move(now);
  m.blocks_level = om.level;
}

// Adds a frame's residual maps (at `lm`'s grid, offset 128) to every cell of the state. Each
// coarse row is spread over a fine row once (fine rows of the same coarse row reuse it), and
// the sums are plain loops over the row.
void apply_residuals(SkelModel& m, const LevelMap& lm, std::span<const std::uint8_t> radius,
                     std::span<const std::uint8_t> colour, int step_units) {
  const std::size_t pixels = m.state_radius.size();
  std::uint16_t* __restrict state_radius = m.state_radius.data();
  std::uint8_t* __restrict state_colour = m.state_colour.data();
  const std::uint8_t* __restrict dr = radius.data();
  const std::uint8_t* __restrict dc = colour.data();
  std::vector<std::int32_t> spread_r;
  std::vector<std::int16_t> spread_c;
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    if (g.empty())
      continue;
    const std::size_t w = std::size_t(g.width);
    spread_r.resize(w);
    spread_c.resize(3 * w);
    std::int32_t* __restrict er = spread_r.data();
    std::int16_t* __restrict ec = spread_c.data();
    const int* __restrict cols = lm.cols[l].data();
    int spread_row = -1;
    for (int j = 0; j < g.height; ++j) {
      const int coarse = lm.rows[l][std::size_t(j)];
      if (coarse != spread_row) {
        const std::size_t coarse_row = pixel(lm.atlas.boxes[l], lm.atlas.width, 0, coarse);
        for (std::size_t i = 0; i < w; ++i) {
          const std::size_t b = coarse_row + std::size_t(cols[i]);
          er[i] = (int(dr[b]) - 128) * step_units;
          for (std::size_t ch = 0; ch < 3; ++ch)
            ec[ch * w + i] = std::int16_t(int(dc[3 * b + ch]) - 128);
        }
        spread_row = coarse;
      }
      const std::size_t row = pixel(m.atlas.boxes[l], m.atlas.width, 0, j);
      std::uint16_t* __restrict sr = state_radius + row;
      for (std::size_t i = 0; i < w; ++i)
        sr[i] = std::uint16_t(std::clamp(std::int32_t(sr[i]) + er[i], 0, 65535));
      for (std::size_t ch = 0; ch < 3; ++ch) {
        std::uint8_t* __restrict sc = state_colour + ch * pixels + row;
        const std::int16_t* __restrict e = ec + ch * w;
        for (std::size_t i = 0; i < w; ++i)
          sc[i] = std::uint8_t(std::clamp(std::int16_t(std::int16_t(sc[i]) + e[i]), std::int16_t(0),
                                          std::int16_t(255)));
      }
    }
  }
}

void check_atlas(const AtlasLayout& a, ByteReader* r) {
  if (a.pixels() > kMaxAtlasPixels) {
    const std::string message = "the link grids need an atlas of " + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + " pixels, more than allowed";
    if (r)
      r->fail(message);
    throw core::Error("tiskel: " + message);
  }
}

void deflate_bits(const std::vector<std::uint8_t>& bits, std::vector<std::uint8_t>& out) {
  uLongf size = compressBound(uLong(bits.size()));
  out.resize(size);
  if (compress2(out.data(), &size, bits.data(), uLong(bits.size()), 9) != Z_OK)
    throw core::Error("tiskel: cannot deflate the occupancy mask");
  out.resize(size);
}

// The atlas pixel of the cell of link l's grid (not empty) that holds height h and angle theta.
inline std::size_t cell_of(const SkelModel& m, std::size_t l, float h, float theta) {
  const GridShape& g = m.shapes[l];
  const float span = g.h_max_m - g.h_min_m;
  const int col = int(std::clamp(theta * float(g.width / (2 * M_PI)), 0.0f, float(g.width - 1)));
  const int row =
      span > 0
          ? int(std::clamp((h - g.h_min_m) / span * float(g.height), 0.0f, float(g.height - 1)))
          : 0;
  return pixel(m.atlas.boxes[l], m.atlas.width, col, row);
}

// The key frames' radius step in kRadiusStep units.
// The delta poses' tolerance, in kPositionStep.
int pose_tolerance_units(const SkelEncoderOptions& o) {
  return int(std::clamp<long>(std::lround(o.pose_tolerance_mm * 1e-3 / kPositionStep), 1, 255));
}

int model_step_units(const SkelEncoderOptions& o) {
  return int(std::lround(o.model_depth_step_mm * 1e-3 / kRadiusStep));
}

// std::lround for a float in int range, inline.
int round_half_away(float v) {
  return int(v + std::copysign(0.5f, v));
}

// v rounded to float32 precision. Through a volatile: GCC 12.2 at -O3 with -fPIC vectorises
// (double)(float) on pairs of doubles into nothing, leaving them unrounded.
double as_float32(double v) {
  volatile float f = float(v);
  return double(f);
}

Eigen::Vector3d as_float32(const Eigen::Vector3d& v) {
  return {as_float32(v.x()), as_float32(v.y()), as_float32(v.z())};
}

}  // namespace

void check_encoder_options(const SkelEncoderOptions& o) {
  auto bad = [](const std::string& what) { throw core::Error("tiskelenc: " + what); };
  if (o.residual_level < 0 || o.residual_level > 100)
    bad("residual level " + std::to_string(o.residual_level) + " is not in 0..100");
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100)
    bad("JPEG quality " + std::to_string(o.jpeg_quality) + " is not in 1..100");
  if (o.model_jpeg_quality < 1 || o.model_jpeg_quality > 100)
    bad("model JPEG quality " + std::to_string(o.model_jpeg_quality) + " is not in 1..100");
  if (!(o.depth_step_mm >= 0.1 && o.depth_step_mm <= 25.5))
    bad("depth step " + std::to_string(o.depth_step_mm) + " mm is not in 0.1..25.5");
  if (!(o.grid_density >= 0.25 && o.grid_density <= 4))
    bad("grid density " + std::to_string(o.grid_density) + " cells per point is not in 0.25..4");
  if (!(o.model_depth_step_mm >= 0.1 && o.model_depth_step_mm <= 25.5))
    bad("model depth step " + std::to_string(o.model_depth_step_mm) + " mm is not in 0.1..25.5");
  if (o.model_radius_quality < 1 || o.model_radius_quality > 100)
    bad("model radius quality " + std::to_string(o.model_radius_quality) + " is not in 1..100");
  if (o.smoothing < 0 || o.smoothing > 4)
    bad("smoothing " + std::to_string(o.smoothing) + " cells is not in 0..4");
  if (!(o.noise_threshold_mm >= 0))
    bad("the noise threshold must be >= 0 mm");
  if (!(o.noisy_step >= 0 && o.noisy_step <= 2))
    bad("noisy step " + std::to_string(o.noisy_step) + " is not in 0..2");
  if (!(o.residual_memory >= 0 && o.residual_memory <= 1000))
    bad("residual memory " + std::to_string(o.residual_memory) + " points is not in 0..1000");
  if (o.model_closing < 0 || o.model_closing > 4)
    bad("model closing " + std::to_string(o.model_closing) + " is not in 0..4");
  if (o.occupancy_level < 1 || o.occupancy_level > 100)
    bad("occupancy level " + std::to_string(o.occupancy_level) + " is not in 1..100");
  if (!(o.dead_zone >= 0 && o.dead_zone <= 4))
    bad("dead zone " + std::to_string(o.dead_zone) + " steps is not in 0..4");
  if (!(o.nearest_reach_m >= 0 && o.nearest_reach_m <= 1))
    bad("the nearest-link reach must be in 0..1 m");
  if (!(o.pose_tolerance_mm >= 0.1 && o.pose_tolerance_mm <= 25.5))
    bad("pose tolerance " + std::to_string(o.pose_tolerance_mm) + " mm is not in 0.1..25.5");
  if (o.png.level < 0 || o.png.level > 9)
    bad("PNG level " + std::to_string(o.png.level) + " is not in 0..9");
}

namespace {

// The level maps of one model, made when first needed (both ends; cleared with a new model).
struct LevelCache {
  std::vector<LevelMap> maps;  // by level - 1
  std::vector<bool> made;
  const LevelMap& get(const SkelModel& m, int level) {
    if (made.size() != 100) {
      maps.resize(100);
      made.assign(100, false);
    }
    if (!made[std::size_t(level - 1)]) {
      maps[std::size_t(level - 1)] = make_level_map(m, level);
      made[std::size_t(level - 1)] = true;
    }
    return maps[std::size_t(level - 1)];
  }
  void clear() { made.clear(); }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Encoder

struct SkelEncoder::Scratch {
  // Per point of the frame: link (-1: not coded), height, angle, radius.
  std::vector<int> link;
  std::vector<float> h, theta, r;
  // Per fine atlas pixel: the frame's points.
  std::vector<std::uint32_t> count;
  std::vector<float> cell_r, cell_rgb;  // the means
  // Per fine atlas pixel, since the key frame: the cells' radius and colour filtered over time,
  // and the points that weigh in them.
  std::vector<float> filter_r, filter_rgb, filter_w;
  LevelCache levels;
  std::vector<std::uint8_t> image8, rgb, bits, section, pose_section;
};

SkelEncoder::SkelEncoder(const core::Skeleton& skeleton, const SkelEncoderOptions& options)
    : scratch_(std::make_unique<Scratch>()) {
  {
    // Refused now rather than at the first key frame.
    std::vector<std::uint8_t> section;
    ByteWriter w(section);
    write_skeleton(w, skeleton);
  }
  // The decoder sees float32 coordinates: use exactly those.
  auto s = std::make_shared<core::Skeleton>();
  for (const core::Link& in : skeleton.links) {
    core::Link l = in;
    l.joint_rest_m = as_float32(in.joint_rest_m);
    l.tip_rest_m = as_float32(in.tip_rest_m);
    l.radius_m = as_float32(in.radius_m);
    s->links.push_back(std::move(l));
  }
  s->validate();
  skeleton_ = std::move(s);
  set_options(options);
}

SkelEncoder::~SkelEncoder() = default;

void SkelEncoder::set_options(const SkelEncoderOptions& options) {
  check_encoder_options(options);
  options_ = options;
}

void SkelEncoder::assign(const core::PointCloud& cloud,
                         const std::vector<Eigen::Isometry3d>& transforms, SkelEncodeStats& stats) {
  // Each point goes to the link whose cylinder surface is nearest, within the segmentation's
  // allowance (skeleton/segmentation.h, the same rule in float, over the candidate links of a
  // coarse grid), and gets its cylindrical coordinates from the same arithmetic.
  Scratch& s = *scratch_;
  const core::Skeleton& skel = *skeleton_;
  const std::size_t links = skel.links.size();
  const skeleton::PosedCylinders cylinders(skel, transforms);
  struct Cylinder {
    Eigen::Vector3f joint, axis, e1, e2;
    float length, radius, allowed;
  };
  std::vector<Cylinder> cyl(links);
  for (std::size_t l = 0; l < links; ++l) {
    const LinkFrame f = link_frame(skel.links[l]);
    const Eigen::Matrix3f rot = transforms[l].linear().cast<float>();
    Cylinder& c = cyl[l];
    c.joint = cylinders.joint[l].cast<float>();
    const Eigen::Vector3f d = (cylinders.tip[l] - cylinders.joint[l]).cast<float>();
    c.length = d.norm();
    c.axis = d / c.length;
    c.e1 = rot * f.e1;
    c.e2 = rot * f.e2;
    c.radius = float(skel.links[l].radius_m);
    c.allowed = float(options_.segmentation.max_outside * skel.links[l].radius_m +
                      options_.segmentation.margin_m);
  }
  const bool nearest = options_.unexplained == UnexplainedPoints::kNearestLink;
  const float reach = float(options_.nearest_reach_m);
  // The candidate grid covers every point that can be coded: a point goes to a link only within
  // its allowance (or the reach) of its surface, so it lies in that link's box padded by both.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const Cylinder& c : cyl) {
    // (1 mm more for rounding)
    const float pad = c.radius + std::max(c.allowed, nearest ? reach : 0.0f) + 1e-3f;
    const Eigen::Vector3f tip = c.joint + c.length * c.axis;
    lo = lo.cwiseMin((c.joint.cwiseMin(tip).array() - pad).matrix());
    hi = hi.cwiseMax((c.joint.cwiseMax(tip).array() + pad).matrix());
  }
  skeleton::LinkCandidates grid(cylinders, {lo, hi}, 0.035);
  const std::size_t n = cloud.size();
  s.link.assign(n, -1);
  s.h.resize(n);
  s.theta.resize(n);
  s.r.resize(n);
  stats.coded_points = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = cloud.position(i);
    if (!p.allFinite())
      continue;
    // The nearest surface, without branches in the loop (a point's candidates are usually one
    // to three).
    int best = -1;
    float best_outside = std::numeric_limits<float>::infinity(), best_t = 0, best_r = 0;
    for (const std::int16_t l : grid.candidates(p)) {
      const Cylinder& c = cyl[std::size_t(l)];
      const Eigen::Vector3f d = p - c.joint;
      const float t = d.dot(c.axis);
      const float rr = (d - t * c.axis).norm();
      const float radial = rr - c.radius, beyond = std::max(-t, t - c.length);
      // The distance to the surface outside (sqrt(x * x) is x exactly), the depth inside.
      const float rp = std::max(radial, 0.0f), bp = std::max(beyond, 0.0f);
      const float out = std::sqrt(rp * rp + bp * bp);
      const float outside = out > 0 ? out : std::max(radial, beyond);
      const bool nearer = outside < best_outside;
      best_outside = nearer ? outside : best_outside;
      best = nearer ? l : best;
      best_t = nearer ? t : best_t;
      best_r = nearer ? rr : best_r;
    }
    if (best < 0 ||
        !(best_outside <= cyl[std::size_t(best)].allowed || (nearest && best_outside <= reach)))
      continue;
    const Cylinder& c = cyl[std::size_t(best)];
    const Eigen::Vector3f d = p - c.joint;
    s.link[i] = best;
    s.h[i] = best_t;
    s.r[i] = best_r;
    s.theta[i] = turn_angle(d.dot(c.e1), d.dot(c.e2));
    ++stats.coded_points;
  }
  stats.dropped_points = n - stats.coded_points;
}

void SkelEncoder::accumulate(const core::PointCloud& cloud, const SkelModel& m) {
  // Each cell's mean radius and colour over the frame's points in it.
  Scratch& s = *scratch_;
  const std::size_t pixels = m.atlas.pixels();
  s.cell_r.assign(pixels, 0);
  s.cell_rgb.assign(3 * pixels, 0);
  s.count.assign(pixels, 0);
  const std::uint8_t* rgb = cloud.rgb().data();
  for (std::size_t i = 0; i < s.link.size(); ++i) {
    const int l = s.link[i];
    if (l < 0)
      continue;
    if (m.shapes[std::size_t(l)].empty())
      continue;
    const std::size_t k = cell_of(m, std::size_t(l), s.h[i], s.theta[i]);
    s.cell_r[k] += s.r[i];
    s.cell_rgb[3 * k] += rgb[3 * i];
    s.cell_rgb[3 * k + 1] += rgb[3 * i + 1];
    s.cell_rgb[3 * k + 2] += rgb[3 * i + 2];
    ++s.count[k];
  }
  for (std::size_t k = 0; k < pixels; ++k)
    if (const std::uint32_t c = s.count[k]) {
      const float inv = 1.0f / float(c);
      s.cell_r[k] *= inv;
      for (std::size_t ch = 0; ch < 3; ++ch)
        s.cell_rgb[3 * k + ch] *= inv;
    }
}

bool SkelEncoder::noisy() const {
  return noise_m_ >= options_.noise_threshold_mm * 1e-3;
}

float SkelEncoder::measure_noise(const SkelModel& m) const {
  // The spread of the radii within the cells, pooled over the cells that hold two points or
  // more, leaving out those whose own spread is more than three times the median's (a cell
  // across a fold or an edge).
  const Scratch& s = *scratch_;
  const std::size_t pixels = m.atlas.pixels();
  std::vector<float> squares(pixels, 0);
  for (std::size_t i = 0; i < s.link.size(); ++i) {
    const int l = s.link[i];
    if (l < 0 || m.shapes[std::size_t(l)].empty())
      continue;
    const std::size_t k = cell_of(m, std::size_t(l), s.h[i], s.theta[i]);
    const float d = s.r[i] - s.cell_r[k];
    squares[k] += d * d;
  }
  std::vector<float> variance;
  for (std::size_t k = 0; k < pixels; ++k)
    if (s.count[k] >= 2)
      variance.push_back(squares[k] / float(s.count[k] - 1));
  if (variance.empty())
    return 0;
  std::nth_element(variance.begin(), variance.begin() + std::ptrdiff_t(variance.size() / 2),
                   variance.end());
  const float limit = 9 * variance[variance.size() / 2];
  double sum = 0, dof = 0;
  for (std::size_t k = 0; k < pixels; ++k)
    if (s.count[k] >= 2 && squares[k] / float(s.count[k] - 1) <= limit) {
      sum += squares[k];
      dof += s.count[k] - 1;
    }
  return dof > 0 ? float(std::sqrt(sum / dof)) : 0.0f;
}

void SkelEncoder::filter_cells(const AtlasLayout& atlas, bool key) {
  // On noisy input the frame's cell radii smoothed, and each cell's radius and colour since the
  // key frame: the points' mean, the older points forgotten once residual_memory points weigh
  // in (0: this frame's mean alone).
  Scratch& s = *scratch_;
  const std::size_t pixels = s.count.size();
  if (noisy())
    smooth_cells(atlas, s.count, s.cell_r, options_.smoothing);
  if (key) {
    s.filter_r = s.cell_r;
    s.filter_rgb = s.cell_rgb;
    s.filter_w.assign(pixels, 0);
    for (std::size_t k = 0; k < pixels; ++k)
      s.filter_w[k] = float(s.count[k]);
    return;
  }
  const float memory = float(options_.residual_memory);
  if (!noisy() || memory <= 0)
    return;
  // A change beyond three times what the noise explains is the surface moving (clothes,
  // skin, a pose error): the cell starts again from this frame.
  const float noise = std::max(noise_m_, 1e-4f);
  for (std::size_t k = 0; k < pixels; ++k) {
    const std::uint32_t c = s.count[k];
    if (!c)
      continue;
    float w = s.filter_w[k];
    const float d = s.cell_r[k] - s.filter_r[k];
    if (d * d > 9 * noise * noise * (1 / float(c) + (w > 0 ? 1 / w : 1e9f)))
      w = 0;
    const float a = float(c) / (w + float(c));
    s.filter_r[k] += a * (s.cell_r[k] - s.filter_r[k]);
    s.cell_r[k] = s.filter_r[k];
    for (std::size_t ch = 0; ch < 3; ++ch) {
      float& f = s.filter_rgb[3 * k + ch];
      f += a * (s.cell_rgb[3 * k + ch] - f);
      s.cell_rgb[3 * k + ch] = f;
    }
    s.filter_w[k] = std::min(w + float(c), memory);
  }
}

void SkelEncoder::encode(const core::PointCloud& cloud, const core::Pose& pose, bool key,
                         std::vector<std::uint8_t>& out, SkelEncodeStats* stats_out) {
  const double start_ms = core::thread_cpu_ms();
  if (pose.local_rotations.size() != skeleton_->links.size())
    throw core::Error("tiskelenc: the pose has " + std::to_string(pose.local_rotations.size()) +
                      " rotations for a skeleton of " + std::to_string(skeleton_->size()) +
                      " links");
  SkelEncodeStats stats;
  stats.input_points = cloud.size();
  if (!model_)
    key = true;
  // A delta frame's pose is the one the decoder rebuilds from the coded differences: the points
  // are moved with it.
  scratch_->pose_section.clear();
  if (key)
    pose_ = quantise_pose(pose);
  std::vector<Eigen::Isometry3d> transforms = core::forward_kinematics(
      *skeleton_, key ? dequantise_pose(pose_) : poses_.encode(pose, scratch_->pose_section));
  // A motion-only delta frame needs nothing of the cloud.
  const bool motion_only = !key && options_.residual_level == 0;
  const double assign_start = core::thread_cpu_ms();
  if (!motion_only)
    assign(cloud, transforms, stats);
  else
    stats.coded_points = 0, stats.dropped_points = 0;
  if (!key && !motion_only) {
    // A link that holds many points now but had too few in the key frame has no grid: refresh.
    std::vector<std::size_t> gridless(model_->shapes.size(), 0);
    for (const int l : scratch_->link)
      if (l >= 0 && model_->shapes[std::size_t(l)].empty() &&
          ++gridless[std::size_t(l)] >= kRefreshPoints)
        key = true;
    if (key) {
      // A key frame after all: the exact pose (the pose coder starts again from it).
      pose_ = quantise_pose(pose);
      transforms = core::forward_kinematics(*skeleton_, dequantise_pose(pose_));
      assign(cloud, transforms, stats);
    }
  }
  stats.key = key;
  stats.frame_number = next_frame_;
  stats.assign_ms = core::thread_cpu_ms() - assign_start;
  try {
    if (key) {
      encode_key(cloud, out, stats);
    } else {
      const double resample_start = core::thread_cpu_ms();
      if (!motion_only) {
        accumulate(cloud, *model_);
        filter_cells(model_->atlas, false);
      }
      stats.resample_ms = core::thread_cpu_ms() - resample_start;
      encode_delta(out, stats);
    }
  } catch (...) {
    // The state may have moved for a frame that never went out: start again from a key frame.
    model_.reset();
    throw;
  }
  ++next_frame_;
  stats.bytes = out.size();
  stats.model_cells = model_->cells;
  stats.cpu_ms = core::thread_cpu_ms() - start_ms;
  stats.code_ms = stats.cpu_ms - stats.assign_ms - stats.resample_ms;
  if (stats_out)
    *stats_out = stats;
}

void SkelEncoder::encode_key(const core::PointCloud& cloud, std::vector<std::uint8_t>& out,
                             SkelEncodeStats& stats) {
  Scratch& s = *scratch_;
  const core::Skeleton& skel = *skeleton_;
  const std::size_t links = std::size_t(skel.size());
  SkelModel m;
  m.skeleton = skeleton_;
  m.key_frame = next_frame_;
  m.frames.resize(links);
  for (std::size_t l = 0; l < links; ++l)
    m.frames[l] = link_frame(skel.links[l]);
  // Grid shapes from the points of each link.
  std::vector<std::vector<float>> radii(links);
  std::vector<float> h_min(links, std::numeric_limits<float>::infinity()),
      h_max(links, -std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < s.link.size(); ++i) {
    const int l = s.link[i];
    if (l < 0)
      continue;
    radii[std::size_t(l)].push_back(s.r[i]);
    h_min[std::size_t(l)] = std::min(h_min[std::size_t(l)], s.h[i]);
    h_max[std::size_t(l)] = std::max(h_max[std::size_t(l)], s.h[i]);
  }
  m.shapes.resize(links);
  m.radius_base.assign(links, 0);
  std::vector<Eigen::Vector2i> sizes(links, Eigen::Vector2i::Zero());
  for (std::size_t l = 0; l < links; ++l) {
    auto& r = radii[l];
    if (r.size() < kMinGridPoints)
      continue;
    std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
    const float median = r[r.size() / 2];
    m.shapes[l] = grid_shape(r.size(), median, h_min[l], h_max[l], options_.grid_density);
    m.radius_base[l] = std::uint16_t(std::clamp<long>(std::lround(median / kRadiusStep), 1, 65535));
    sizes[l] = {m.shapes[l].width, m.shapes[l].height};
  }
  std::size_t cells = 0;
  for (const GridShape& g : m.shapes)
    cells += g.cells();
  if (cells > kMaxGridCells)
    throw core::Error("tiskelenc: the link grids would have " + std::to_string(cells) +
                      " cells, more than a frame may hold (" + std::to_string(kMaxGridCells) + ")");
  m.atlas = pack_atlas(sizes);
  check_atlas(m.atlas, nullptr);
  const std::size_t pixels = m.atlas.pixels();
  accumulate(cloud, m);
  noise_m_ = measure_noise(m);
  stats.model_noise_mm = 1e3 * double(noise_m_);
  filter_cells(m.atlas, true);
  // Per observed cell: its mean radius as a code of the radius image and its mean colour; the
  // other cells filled from them for JPEG.
  const int step = model_step_units(options_);
  std::vector<std::uint8_t> observed(pixels, 0);
  s.image8.assign(pixels, kResidualZero);
  s.rgb.assign(3 * pixels, kResidualZero);
  for (std::size_t l = 0; l < links; ++l) {
    const GridShape& g = m.shapes[l];
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i) {
        const std::size_t k = pixel(m.atlas.boxes[l], m.atlas.width, i, j);
        if (!s.count[k])
          continue;
        observed[k] = 1;
        const float code =
            (s.cell_r[k] / float(kRadiusStep) - float(m.radius_base[l])) / float(step);
        s.image8[k] = std::uint8_t(std::clamp(round_half_away(code) + 128, 0, 255));
        for (std::size_t ch = 0; ch < 3; ++ch)
          s.rgb[3 * k + ch] = std::uint8_t(std::lround(s.cell_rgb[3 * k + ch]));
      }
  }
  fill_empty_cells<std::uint8_t>(m.atlas, observed, s.image8, 1, true);
  fill_empty_cells<std::uint8_t>(m.atlas, observed, s.rgb, 3, true);
  // The model's surface: the observed cells with the holes between samples closed.
  m.occupied = std::move(observed);
  close_mask(m.atlas, m.occupied, options_.model_closing);

  begin_frame(out, SkelFrameType::kKey, next_frame_);
  ByteWriter w(out);
  write_skeleton(w, skel);
  std::size_t mark = w.size();
  write_pose(w, pose_);
  const int tolerance = pose_tolerance_units(options_);
  w.u8(std::uint8_t(tolerance));
  stats.pose_bytes = w.size() - mark;
  for (std::size_t l = 0; l < links; ++l) {
    const GridShape& g = m.shapes[l];
    w.u16(std::uint16_t(g.width));
    w.u16(std::uint16_t(g.height));
    w.f32(g.h_min_m);
    w.f32(g.h_max_m);
    w.u16(m.radius_base[l]);
  }
  w.u8(std::uint8_t(step));
  m.state_radius.assign(pixels, 0);
  m.state_colour.assign(3 * pixels, kResidualZero);
  if (pixels > 0) {
    s.bits.assign((pixels + 7) / 8, 0);
    for (std::size_t k = 0; k < pixels; ++k)
      if (m.occupied[k])
        s.bits[k / 8] |= std::uint8_t(1u << (k % 8));
    deflate_bits(s.bits, s.section);
    w.block(s.section);
    stats.occupancy_bytes = s.section.size() + 4;
    s.section.clear();
    jpeg_.encode_gray(s.image8, m.atlas.width, m.atlas.height, options_.model_radius_quality,
                      s.section);
    w.block(s.section);
    stats.depth_bytes = s.section.size() + 4;
    // The decoder's radii and colours, not ours.
    jpeg_.decode_gray(s.section, m.atlas.width, m.atlas.height, s.image8);
    s.section.clear();
    jpeg_.encode(s.rgb, m.atlas.width, m.atlas.height, options_.model_jpeg_quality, s.section);
    w.block(s.section);
    stats.colour_bytes = s.section.size() + 4;
    jpeg_.decode(s.section, m.atlas.width, m.atlas.height, m.state_colour);
    set_model_radius(m, s.image8, step);
  }
  end_frame(out);
  finish_model(m);
  model_ = std::move(m);
  poses_.reset(skel, pose_, tolerance);
  s.levels.clear();
}

void SkelEncoder::encode_delta(std::vector<std::uint8_t>& out, SkelEncodeStats& stats) {
  Scratch& s = *scratch_;
  SkelModel& m = *model_;
  const int level = options_.residual_level;
  stats.residual_level = level;
  begin_frame(out, SkelFrameType::kDelta, next_frame_);
  ByteWriter w(out);
  // The level, then the pose (coded by encode()): to the end of a motion-only frame, else
  // after its size.
  w.u8(std::uint8_t(level));
  const std::size_t mark = w.size();
  if (level > 0)
    w.varint(std::uint32_t(s.pose_section.size()));
  w.bytes(s.pose_section);
  stats.pose_bytes = w.size() - mark;
  if (level > 0 && m.atlas.pixels() > 0) {
    const int occupancy_level = std::min(options_.occupancy_level, level);
    // On noisy input a step below half the noise would code the noise that smoothing leaves.
    const double step_mm =
        noisy() ? std::max(options_.depth_step_mm, options_.noisy_step * 1e3 * double(noise_m_))
                : options_.depth_step_mm;
    const int step_units = int(std::clamp<long>(std::lround(step_mm * 1e-3 / kRadiusStep), 1, 255));
    w.u8(std::uint8_t(occupancy_level));
    w.u8(std::uint8_t(step_units));
    const std::size_t shapes = m.shapes.size();
    // Occupancy: per block, whether it holds points now, against the last frame's blocks.
    {
      const LevelMap& om = s.levels.get(m, occupancy_level);
      std::vector<std::uint8_t> now(om.blocks, 0);
      for (std::size_t l = 0; l < shapes; ++l) {
        const GridShape& g = m.shapes[l];
        for (int j = 0; j < g.height; ++j)
          for (int i = 0; i < g.width; ++i)
            now[om.block(l, i, j)] |= s.count[pixel(m.atlas.boxes[l], m.atlas.width, i, j)] > 0;
      }
      const std::vector<std::uint8_t> before = previous_blocks(m, om);
      s.bits.assign((om.blocks + 7) / 8, 0);
      for (std::size_t b = 0; b < om.blocks; ++b)
        if (now[b] != before[b])
          s.bits[b / 8] |= std::uint8_t(1u << (b % 8));
      deflate_bits(s.bits, s.section);
      w.block(s.section);
      stats.occupancy_bytes = s.section.size() + 4;
      apply_occupancy(m, om, std::move(now));
    }
    // Residuals at the level's grid: this frame minus the state, averaged over the fine cells
    // that hold points now.
    const LevelMap& lm = s.levels.get(m, level);
    const std::size_t coarse = lm.atlas.pixels();
    std::vector<float> sum_r(coarse, 0), sum_c(3 * coarse, 0);
    std::vector<std::uint32_t> n(coarse, 0);
    for (std::size_t l = 0; l < shapes; ++l) {
      const GridShape& g = m.shapes[l];
      if (g.empty())
        continue;
      const AtlasBox& box = m.atlas.boxes[l];
      const AtlasBox& cbox = lm.atlas.boxes[l];
      for (int j = 0; j < g.height; ++j)
        for (int i = 0; i < g.width; ++i) {
          const std::size_t k = pixel(box, m.atlas.width, i, j);
          if (!s.count[k])
            continue;
          const std::size_t b =
              pixel(cbox, lm.atlas.width, lm.cols[l][std::size_t(i)], lm.rows[l][std::size_t(j)]);
          sum_r[b] += s.cell_r[k] / float(kRadiusStep) - float(m.state_radius[k]);
          for (std::size_t ch = 0; ch < 3; ++ch)
            sum_c[3 * b + ch] +=
                s.cell_rgb[3 * k + ch] - float(m.state_colour[ch * m.atlas.pixels() + k]);
          ++n[b];
        }
    }
    s.image8.assign(coarse, kResidualZero);
    s.rgb.assign(3 * coarse, kResidualZero);
    for (std::size_t b = 0; b < coarse; ++b) {
      if (!n[b])
        continue;
      const float inv = 1.0f / float(n[b]);
      // Dead zone: a residual within dead_zone steps of 0 is 0 (the input's own noise).
      const float v = sum_r[b] * inv / float(step_units);
      const float dz = float(options_.dead_zone);
      const float q =
          std::clamp(std::copysign(std::max(std::abs(v) - dz, 0.0f), v), -127.0f, 127.0f);
      s.image8[b] = std::uint8_t(round_half_away(q) + 128);
      for (std::size_t ch = 0; ch < 3; ++ch)
        s.rgb[3 * b + ch] = std::uint8_t(
            round_half_away(std::clamp(sum_c[3 * b + ch] * inv, -128.0f, 127.0f)) + 128);
    }
    s.section.clear();
    encode_png_gray8(s.image8, lm.atlas.width, lm.atlas.height, s.section, options_.png);
    w.block(s.section);
    stats.depth_bytes = s.section.size() + 4;
    s.section.clear();
    jpeg_.encode(s.rgb, lm.atlas.width, lm.atlas.height, options_.jpeg_quality, s.section);
    w.block(s.section);
    stats.colour_bytes = s.section.size() + 4;
    // The decoder's colours, not ours.
    jpeg_.decode(s.section, lm.atlas.width, lm.atlas.height, s.rgb);
    apply_residuals(m, lm, s.image8, s.rgb, step_units);
  }
  end_frame(out);
}

// ---------------------------------------------------------------------------------------------
// Decoder

struct SkelDecoder::Scratch {
  std::vector<float> radius_m;  // per fine atlas pixel, of the frame
  // Reconstruction, per link or row: sub-column directions, the shown columns of a row, three
  // rows of radius and colour, and each sub-cell's points for the row.
  std::vector<float> dirs, rows, near, sub_radius;
  std::vector<int> shown;
  std::vector<std::int32_t> sub_rgb;
  LevelCache levels;
  std::vector<std::uint8_t> bits, radius_residual, colour_residual, model_codes;
};

SkelDecoder::SkelDecoder(const SkelDecoderOptions& options)
    : scratch_(std::make_unique<Scratch>()) {
  set_options(options);
}

void SkelDecoder::set_options(const SkelDecoderOptions& options) {
  if (options.upsample < 1 || options.upsample > 4)
    throw core::Error("tiskeldec: upsample " + std::to_string(options.upsample) +
                      " is not in 1..4");
  if (!(options.blend_limit_m >= 0))
    throw core::Error("tiskeldec: the blend limit must be >= 0");
  options_ = options;
}
SkelDecoder::~SkelDecoder() = default;

void SkelDecoder::reset() {
  model_.reset();
  chain_ok_ = false;
  scratch_->levels.clear();
}

SkelDecodeStatus SkelDecoder::decode(std::span<const std::uint8_t> frame, SkelDecodedFrame& out) {
  const SkelFrameHeader header = parse_frame_header(frame);
  if (header.type == SkelFrameType::kConfig) {
    // The topology alone: neither the model nor the chain of frames changes.
    out.skeleton = std::make_shared<const core::Skeleton>(read_config_frame(frame));
    out.frame_number = header.frame_number;
    out.cloud.resize(0);
    return SkelDecodeStatus::kConfig;
  }
  ByteReader r(frame_body(frame), "tiskel frame " + std::to_string(header.frame_number));
  // A delta frame has the low 16 bits of its number: it must follow the last frame.
  if (header.type == SkelFrameType::kDelta &&
      (!model_ || !chain_ok_ || header.frame_number != ((last_frame_ + 1) & 0xffffu)))
    return SkelDecodeStatus::kNeedKeyFrame;
  const std::uint32_t number =
      header.type == SkelFrameType::kDelta ? last_frame_ + 1 : header.frame_number;
  const double start_ms = core::thread_cpu_ms();
  try {
    // A key frame that fails ends the old model's deltas too; a delta that fails breaks the
    // chain of poses.
    if (header.type == SkelFrameType::kDelta)
      decode_delta(r, number, out);
    else
      decode_key(r, number, out);
  } catch (...) {
    chain_ok_ = false;
    throw;
  }
  last_frame_ = number;
  chain_ok_ = true;
  out.frame_number = number;
  out.cpu_ms = core::thread_cpu_ms() - start_ms;
  out.read_ms = out.cpu_ms - out.state_ms - out.reconstruct_ms;
  return SkelDecodeStatus::kDecoded;
}

void SkelDecoder::decode_key(ByteReader& r, std::uint32_t frame_number, SkelDecodedFrame& out) {
  const auto skeleton = std::make_shared<const core::Skeleton>(read_skeleton(r));
  const int links = skeleton->size();
  const QuantisedPose pose = read_pose(r, links);
  const int tolerance = r.u8("pose tolerance");
  if (tolerance < 1)
    r.fail("the pose tolerance is 0");
  SkelModel m;
  m.skeleton = skeleton;
  m.key_frame = frame_number;
  m.frames.resize(std::size_t(links));
  m.shapes.resize(std::size_t(links));
  m.radius_base.assign(std::size_t(links), 0);
  std::vector<Eigen::Vector2i> sizes(std::size_t(links), Eigen::Vector2i::Zero());
  for (int l = 0; l < links; ++l) {
    m.frames[std::size_t(l)] = link_frame(skeleton->links[std::size_t(l)]);
    GridShape& g = m.shapes[std::size_t(l)];
    g.width = r.u16("grid width");
    g.height = r.u16("grid height");
    g.h_min_m = r.f32("grid h_min");
    g.h_max_m = r.f32("grid h_max");
    if ((g.width == 0) != (g.height == 0) || g.width > kMaxGridSide || g.height > kMaxGridSide ||
        !(std::abs(g.h_min_m) <= kMaxCoordinate) || !(std::abs(g.h_max_m) <= kMaxCoordinate) ||
        g.h_max_m < g.h_min_m)
      r.fail("link " + std::to_string(l) + " has an invalid grid (" + std::to_string(g.width) +
             "x" + std::to_string(g.height) + ")");
    m.radius_base[std::size_t(l)] = r.u16("radius base");
    sizes[std::size_t(l)] = {g.width, g.height};
  }
  const int step = r.u8("model radius step");
  if (step < 1)
    r.fail("the model radius step is 0");
  std::size_t cells = 0;
  for (const GridShape& g : m.shapes)
    cells += g.cells();
  if (cells > kMaxGridCells)
    r.fail("the link grids have " + std::to_string(cells) + " cells, more than the " +
           std::to_string(kMaxGridCells) + " a frame may hold");
  m.atlas = pack_atlas(sizes);
  check_atlas(m.atlas, &r);
  const std::size_t pixels = m.atlas.pixels();
  Scratch& s = *scratch_;
  m.occupied.assign(pixels, 0);
  m.state_radius.assign(pixels, 0);
  m.state_colour.assign(3 * pixels, kResidualZero);
  s.model_codes.resize(pixels);
  if (pixels > 0) {
    s.bits.assign((pixels + 7) / 8, 0);
    const auto packed = r.block("model occupancy");
    uLongf size = uLongf(s.bits.size());
    if (uncompress(s.bits.data(), &size, packed.data(), uLong(packed.size())) != Z_OK ||
        size != s.bits.size())
      r.fail("the model occupancy does not inflate to " + std::to_string(s.bits.size()) + " bytes");
    try {
      jpeg_.decode_gray(r.block("model radius"), m.atlas.width, m.atlas.height, s.model_codes);
      jpeg_.decode(r.block("model colour"), m.atlas.width, m.atlas.height, m.state_colour);
    } catch (const core::Error& e) {
      r.fail(std::string("model maps: ") + e.what());
    }
  }
  if (r.remaining() != 0)
    r.fail(std::to_string(r.remaining()) + " bytes left after the key frame");
  const double state_start = core::thread_cpu_ms();
  if (pixels > 0) {
    // Only grid cells are cells: a bit set in the padding is no surface.
    const std::vector<std::uint8_t> inside = grid_cells(m);
    for (std::size_t k = 0; k < pixels; ++k)
      m.occupied[k] = std::uint8_t(inside[k] & ((s.bits[k / 8] >> (k % 8)) & 1));
    set_model_radius(m, s.model_codes, step);
  }
  finish_model(m);
  model_ = std::move(m);
  scratch_->levels.clear();
  poses_.reset(*skeleton, pose, tolerance);
  out.key = true;
  out.residual_level = 0;
  out.skeleton = skeleton;
  out.pose = dequantise_pose(pose);
  out.link_transforms = core::forward_kinematics(*skeleton, out.pose);
  out.state_ms = core::thread_cpu_ms() - state_start;
  reconstruct(out.link_transforms, out.cloud, out.reconstruct_ms);
}

void SkelDecoder::decode_delta(ByteReader& r, std::uint32_t, SkelDecodedFrame& out) {
  Scratch& s = *scratch_;
  SkelModel& m = *model_;
  const int level = r.u8("residual level");
  if (level > 100)
    r.fail("residual level " + std::to_string(level) + " is not in 0..100");
  core::Pose pose = poses_.decode(
      level == 0 ? r.bytes(r.remaining(), "pose") : r.bytes(r.varint("pose size"), "pose"), r);
  const std::size_t pixels = m.atlas.pixels();
  int step_units = 0, occupancy_level = 0;
  std::vector<std::uint8_t> now;
  const LevelMap* lm = nullptr;
  if (level > 0 && pixels > 0) {
    occupancy_level = r.u8("occupancy level");
    step_units = r.u8("depth step");
    if (occupancy_level < 1 || occupancy_level > level || step_units < 1)
      r.fail("occupancy level " + std::to_string(occupancy_level) + " or depth step " +
             std::to_string(step_units) + " is out of range");
    const LevelMap& om = s.levels.get(m, occupancy_level);
    s.bits.assign((om.blocks + 7) / 8, 0);
    const auto packed = r.block("occupancy");
    uLongf size = uLongf(s.bits.size());
    if (uncompress(s.bits.data(), &size, packed.data(), uLong(packed.size())) != Z_OK ||
        size != s.bits.size())
      r.fail("the occupancy mask does not inflate to " + std::to_string(s.bits.size()) + " bytes");
    now = previous_blocks(m, om);
    for (std::size_t b = 0; b < om.blocks; ++b)
      now[b] ^= (s.bits[b / 8] >> (b % 8)) & 1;
    lm = &s.levels.get(m, level);
    s.radius_residual.resize(lm->atlas.pixels());
    s.colour_residual.resize(3 * lm->atlas.pixels());
    try {
      decode_png_gray8(r.block("radius residual"), lm->atlas.width, lm->atlas.height,
                       s.radius_residual);
      jpeg_.decode(r.block("colour residual"), lm->atlas.width, lm->atlas.height,
                   s.colour_residual);
    } catch (const core::Error& e) {
      r.fail(std::string("residual maps: ") + e.what());
    }
  }
  if (r.remaining() != 0)
    r.fail(std::to_string(r.remaining()) + " bytes left after the delta frame");
  // Everything read and checked: now the state moves.
  const double state_start = core::thread_cpu_ms();
  if (lm) {
    apply_occupancy(m, s.levels.get(m, occupancy_level), std::move(now));
    apply_residuals(m, *lm, s.radius_residual, s.colour_residual, step_units);
  }
  out.key = false;
  out.residual_level = level;
  out.skeleton = m.skeleton;
  out.pose = std::move(pose);
  out.link_transforms = core::forward_kinematics(*m.skeleton, out.pose);
  out.state_ms = core::thread_cpu_ms() - state_start;
  reconstruct(out.link_transforms, out.cloud, out.reconstruct_ms);
}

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

}  // namespace

void SkelDecoder::reconstruct(const std::vector<Eigen::Isometry3d>& transforms,
                              core::PointCloud& cloud, double& cpu_ms) {
  const double start_ms = core::thread_cpu_ms();
  Scratch& s = *scratch_;
  const SkelModel& m = *model_;
  const int u = options_.upsample;
  const std::size_t uu = std::size_t(u) * std::size_t(u);
  // Every atlas pixel's radius in metres where its cell is shown, kHidden elsewhere (so that it
  // never blends); no branch, as about a third of the cells are shown in no particular pattern.
  const std::size_t pixels = m.atlas.pixels();
  s.radius_m.resize(pixels);
  const float none = kHidden;
  std::size_t n = 0;
  for (std::size_t k = 0; k < pixels; ++k) {
    const float shown = float(m.on[k]);
    s.radius_m[k] = float(m.state_radius[k]) * float(kRadiusStep) * shown + (1 - shown) * none;
    n += m.on[k];
  }
  const float* radius_m = s.radius_m.data();
  const std::uint8_t* colour = m.state_colour.data();
  cloud.set_has_cluster(false);
  cloud.resize(n * uu);
  float* xyz = cloud.xyz().data();
  std::uint8_t* rgb = cloud.rgb().data();
  const float blend = float(options_.blend_limit_m);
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
    // The direction of sub-column i (of w * u), per coordinate c: dirs[c * sub_w + i].
    const std::size_t sub_w = w * std::size_t(u);
    s.dirs.resize(3 * sub_w);
    for (std::size_t i = 0; i < sub_w; ++i) {
      const double t = 2 * M_PI * (double(i) + 0.5) / double(sub_w);
      const Eigen::Vector3f d = float(std::cos(t)) * e1 + float(std::sin(t)) * e2;
      for (std::size_t c = 0; c < 3; ++c)
        s.dirs[c * sub_w + i] = d[Eigen::Index(c)];
    }
    const float dh = (g.h_max_m - g.h_min_m) / float(g.height * u);
    const AtlasBox& box = m.atlas.boxes[l];
    const int aw = m.atlas.width;
    s.shown.resize(w + 1);
    if (u > 1) {
      // Three slots of a row's radius and colour, padded by one column each side with the
      // other end of the row (the seam wraps): rows[(4 * slot + c) * (w + 2) + 1 + i], c = 0
      // radius, 1..3 colour.
      s.rows.resize(12 * (w + 2));
    }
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
        for (std::size_t c = 0; c < count; ++c) {
          const std::size_t i = std::size_t(s.shown[c]), k = row + i;
          const float r = radius_m[k];
          for (std::size_t d = 0; d < 3; ++d)
            xyz[3 * out + d] = base[Eigen::Index(d)] + r * s.dirs[d * w + i];
          for (std::size_t ch = 0; ch < 3; ++ch)
            rgb[3 * out + ch] = colour[ch * pixels + k];
          ++out;
        }
        continue;
      }
      // A neighbour blends in when it is shown and its surface is near this cell's (kHidden
      // never is); one that does not, and one beyond the first or last row, is replaced by the
      // cell itself. Rows j - 1, j, j + 1 are in three slots (a row stays in its slot while it
      // is needed; a row beyond the grid is all kHidden).
      const std::size_t stride = w + 2;
      int slot_of[3];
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
          float* __restrict dst = s.rows.data() + 4 * std::size_t(slot) * stride;
          if (jj < 0 || jj >= g.height) {
            std::fill_n(dst, stride, none);
          } else {
            const std::size_t src = pixel(box, aw, 0, jj);
            for (std::size_t i = 0; i < w; ++i)
              dst[1 + i] = radius_m[src + i];
            for (std::size_t ch = 0; ch < 3; ++ch)
              for (std::size_t i = 0; i < w; ++i)
                dst[(1 + ch) * stride + 1 + i] = float(colour[ch * pixels + src + i]);
            for (std::size_t c = 0; c < 4; ++c) {
              dst[c * stride] = dst[c * stride + w];
              dst[c * stride + w + 1] = dst[c * stride + 1];
            }
          }
        }
        slot_of[rr] = slot;
      }
      // The 3 x 3 neighbourhood of each shown cell, gathered: value ch (0 radius, 1..3
      // colour) of neighbour t (rows below to above, columns left to right; 4 is the cell) at
      // near[(4 * t + ch) * count + c].
      s.near.resize(36 * count);
      const float* from[36];
      for (std::size_t t = 0; t < 9; ++t)
        for (std::size_t ch = 0; ch < 4; ++ch)
          from[4 * t + ch] = s.rows.data() + (4 * std::size_t(slot_of[t / 3]) + ch) * stride +
                             std::ptrdiff_t(t % 3);  // column i + dx at 1 + i + dx
      float* __restrict gathered = s.near.data();
      for (std::size_t c = 0; c < count; ++c) {
        const int i = s.shown[c];
#pragma GCC unroll 36
        for (std::size_t v = 0; v < 36; ++v)
          gathered[v * count + c] = from[v][i];
      }
      // Each sub-cell's radius and colour for the shown cells, four cells at a time.
      s.sub_radius.resize(uu * count);
      s.sub_rgb.resize(3 * uu * count);
      for (std::size_t q = 0; q < uu; ++q) {
        const SubCell& sc = sub[q];
        const auto near = [&](int t, std::size_t ch) {
          return s.near.data() + (4 * std::size_t(t) + ch) * count;
        };
        Neighbourhood nb;
        for (std::size_t ch = 0; ch < 4; ++ch) {
          const float** to = ch == 0 ? nb.radius : nb.colour[ch - 1];
          to[0] = near(4, ch);
          to[1] = near(4 + sc.dx, ch);
          to[2] = near(4 + 3 * sc.dy, ch);
          to[3] = near(4 + 3 * sc.dy + sc.dx, ch);
        }
        std::int32_t* rgb_q = s.sub_rgb.data() + 3 * q * count;
        blend_sub_cell(sc, nb, blend, count, s.sub_radius.data() + q * count, rgb_q, rgb_q + count,
                       rgb_q + 2 * count);
      }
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
