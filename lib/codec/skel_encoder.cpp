#include "skel_encoder.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/cpu_time.h"
#include "core/error.h"
#include "skel_model_internal.h"

namespace ti::codec {
namespace {

// A link with fewer points in a key frame gets no grid; a delta frame in which such a link holds
// kRefreshPoints points becomes a key frame.
constexpr std::size_t kMinGridPoints = 20;
constexpr std::size_t kRefreshPoints = 100;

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

namespace {

// A link's cylinder at its pose, for assigning points to links: its joint, unit axis and posed
// link frame (e1, e2), its length and radius, and how far outside it the segmentation allows.
struct Cylinder {
  Eigen::Vector3f joint, axis, e1, e2;
  float length, radius, allowed;
};

std::vector<Cylinder> posed_cylinders(const core::Skeleton& skel,
                                      const std::vector<Eigen::Isometry3d>& transforms,
                                      const skeleton::PosedCylinders& cylinders,
                                      const skeleton::SegmentationOptions& segmentation) {
  const std::size_t links = skel.links.size();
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
    c.allowed = float(segmentation.max_outside * skel.links[l].radius_m + segmentation.margin_m);
  }
  return cyl;
}

}  // namespace

void SkelEncoder::assign(const core::PointCloud& cloud,
                         const std::vector<Eigen::Isometry3d>& transforms, SkelEncodeStats& stats) {
  // Each point goes to the link whose cylinder surface is nearest, within the segmentation's
  // allowance (skeleton/segmentation.h, the same rule in float, over the candidate links of a
  // coarse grid), and gets its cylindrical coordinates from the same arithmetic.
  Scratch& s = *scratch_;
  const core::Skeleton& skel = *skeleton_;
  const skeleton::PosedCylinders cylinders(skel, transforms);
  const std::vector<Cylinder> cyl =
      posed_cylinders(skel, transforms, cylinders, options_.segmentation);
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
  SkelModel m = model_grids();
  accumulate(cloud, m);
  noise_m_ = measure_noise(m);
  stats.model_noise_mm = 1e3 * double(noise_m_);
  filter_cells(m.atlas, true);
  // The model's surface: the observed cells with the holes between samples closed.
  m.occupied = model_images(m);
  close_mask(m.atlas, m.occupied, options_.model_closing);
  write_key(m, out, stats);
  finish_model(m);
  model_ = std::move(m);
  poses_.reset(*skeleton_, pose_, pose_tolerance_units(options_));
  s.levels.clear();
}

SkelModel SkelEncoder::model_grids() const {
  const Scratch& s = *scratch_;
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
  return m;
}

std::vector<std::uint8_t> SkelEncoder::model_images(const SkelModel& m) {
  Scratch& s = *scratch_;
  const std::size_t links = m.shapes.size();
  const std::size_t pixels = m.atlas.pixels();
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
  return observed;
}

void SkelEncoder::write_key(SkelModel& m, std::vector<std::uint8_t>& out, SkelEncodeStats& stats) {
  Scratch& s = *scratch_;
  const core::Skeleton& skel = *skeleton_;
  const std::size_t links = m.shapes.size();
  const std::size_t pixels = m.atlas.pixels();
  const int step = model_step_units(options_);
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
    // Occupancy: per block, whether it holds points now, against the last frame's blocks.
    write_occupancy(w, m, occupancy_level, stats);
    // Residuals at the level's grid: this frame minus the state, averaged over the fine cells
    // that hold points now.
    const LevelMap& lm = residual_images(m, level, step_units);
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

void SkelEncoder::write_occupancy(ByteWriter& w, SkelModel& m, int occupancy_level,
                                  SkelEncodeStats& stats) {
  Scratch& s = *scratch_;
  const std::size_t shapes = m.shapes.size();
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

const LevelMap& SkelEncoder::residual_images(const SkelModel& m, int level, int step_units) {
  Scratch& s = *scratch_;
  const std::size_t shapes = m.shapes.size();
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
    const float q = std::clamp(std::copysign(std::max(std::abs(v) - dz, 0.0f), v), -127.0f, 127.0f);
    s.image8[b] = std::uint8_t(round_half_away(q) + 128);
    for (std::size_t ch = 0; ch < 3; ++ch)
      s.rgb[3 * b + ch] =
          std::uint8_t(round_half_away(std::clamp(sum_c[3 * b + ch] * inv, -128.0f, 127.0f)) + 128);
  }
  return lm;
}

}  // namespace ti::codec
