#include "skel_decoder.h"

#include <zlib.h>

#include <cmath>
#include <string>

#include "core/cpu_time.h"
#include "core/error.h"
#include "skel_model_internal.h"
#include "skel_upsampling.h"

namespace ti::codec {

struct SkelDecoder::Scratch {
  ReconstructScratch reconstruction;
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

namespace {

// The key frame's grids into m (its skeleton set): per link its frame, its grid's shape and
// radius base, checked. Returns the grids' sizes, for the atlas.
std::vector<Eigen::Vector2i> read_grids(ByteReader& r, SkelModel& m) {
  const core::Skeleton& skeleton = *m.skeleton;
  const int links = skeleton.size();
  m.frames.resize(std::size_t(links));
  m.shapes.resize(std::size_t(links));
  m.radius_base.assign(std::size_t(links), 0);
  std::vector<Eigen::Vector2i> sizes(std::size_t(links), Eigen::Vector2i::Zero());
  for (int l = 0; l < links; ++l) {
    m.frames[std::size_t(l)] = link_frame(skeleton.links[std::size_t(l)]);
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
  return sizes;
}

}  // namespace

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
  const std::vector<Eigen::Vector2i> sizes = read_grids(r, m);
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
  reconstruct(*model_, options_, out.link_transforms, scratch_->reconstruction, out.cloud,
              out.reconstruct_ms);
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
  reconstruct(*model_, options_, out.link_transforms, scratch_->reconstruction, out.cloud,
              out.reconstruct_ms);
}

}  // namespace ti::codec
