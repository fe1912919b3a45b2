#include "skel_bitstream.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace ti::codec {
namespace {

std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large buffers in pieces.
  std::size_t done = 0;
  while (done < bytes.size()) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - done, 1u << 30);
    crc = crc32(crc, bytes.data() + done, uInt(n));
    done += n;
  }
  return std::uint32_t(crc);
}

// The first link beyond kMaxCoordinate, or nullptr.
const core::Link* far_link(const core::Skeleton& skeleton) {
  for (const core::Link& l : skeleton.links)
    if (l.joint_rest_m.cwiseAbs().maxCoeff() > kMaxCoordinate ||
        l.tip_rest_m.cwiseAbs().maxCoeff() > kMaxCoordinate || l.radius_m > kMaxCoordinate)
      return &l;
  return nullptr;
}

std::string too_far(const core::Link& l) {
  return "link '" + l.name + "' lies more than " + std::to_string(int(kMaxCoordinate)) +
         " m from the origin";
}

}  // namespace

namespace {

void check_crc(std::span<const std::uint8_t> frame, ByteReader& r) {
  const std::size_t end = frame.size() - kSkelTrailerBytes;
  ByteReader t(frame.subspan(end), "tiskel frame");
  if (t.u32("crc") != crc32_of(frame.first(end)))
    r.fail("CRC mismatch (corrupt frame)");
}

}  // namespace

SkelFrameHeader parse_frame_header(std::span<const std::uint8_t> frame) {
  ByteReader r(frame, "tiskel frame");
  SkelFrameHeader h;
  if (!frame.empty() && frame[0] == kSkelDeltaTag) {
    // A delta frame: tag, frame number (16 bits), body (at least the residual level), CRC.
    constexpr std::size_t least = kSkelDeltaHeaderBytes + 1 + kSkelTrailerBytes;
    if (frame.size() < least)
      r.fail("truncated (" + std::to_string(frame.size()) + " bytes, a delta frame has at least " +
             std::to_string(least) + ")");
    r.u8("tag");
    h.type = SkelFrameType::kDelta;
    h.frame_number = r.u16("frame number");
    h.header_bytes = kSkelDeltaHeaderBytes;
    h.body_bytes = frame.size() - kSkelDeltaHeaderBytes - kSkelTrailerBytes;
    check_crc(frame, r);
    return h;
  }
  if (!frame.empty() && frame[0] >= 0xd0 && frame[0] < 0xe0)
    r.fail("a delta frame of version " + std::to_string(frame[0] - 0xd0) +
           " is not supported (this decoder reads " + std::to_string(kSkelVersion) + ")");
  if (frame.size() < kSkelHeaderBytes + kSkelTrailerBytes)
    r.fail("truncated (" + std::to_string(frame.size()) + " bytes, a frame has at least " +
           std::to_string(kSkelHeaderBytes + kSkelTrailerBytes) + ")");
  const auto magic = r.bytes(4, "magic");
  if (!std::equal(magic.begin(), magic.end(), kSkelMagic.begin()))
    r.fail("bad magic (not a tiskel frame)");
  const std::uint8_t version = r.u8("version");
  if (version != kSkelVersion)
    r.fail("version " + std::to_string(version) + " is not supported (this decoder reads " +
           std::to_string(kSkelVersion) + ")");
  const std::uint8_t type = r.u8("type");
  if (type != std::uint8_t(SkelFrameType::kKey) && type != std::uint8_t(SkelFrameType::kConfig))
    r.fail("unknown frame type " + std::to_string(type) +
           (type == 1 ? " (delta frames have their own header)" : ""));
  h.type = SkelFrameType(type);
  const std::uint16_t flags = r.u16("flags");
  if (flags != 0)
    r.fail("unknown flags " + std::to_string(flags));
  h.frame_number = r.u32("frame number");
  h.body_bytes = r.u32("body size");
  if (h.body_bytes != frame.size() - kSkelHeaderBytes - kSkelTrailerBytes)
    r.fail("the header says " + std::to_string(h.body_bytes) + " body bytes, the frame has " +
           std::to_string(frame.size() - kSkelHeaderBytes - kSkelTrailerBytes) +
           " (truncated or joined frames)");
  check_crc(frame, r);
  return h;
}

std::span<const std::uint8_t> frame_body(std::span<const std::uint8_t> frame) {
  const std::size_t header =
      !frame.empty() && frame[0] == kSkelDeltaTag ? kSkelDeltaHeaderBytes : kSkelHeaderBytes;
  return frame.subspan(header, frame.size() - header - kSkelTrailerBytes);
}

void begin_frame(std::vector<std::uint8_t>& out, SkelFrameType type, std::uint32_t frame_number) {
  out.clear();
  ByteWriter w(out);
  if (type == SkelFrameType::kDelta) {
    w.u8(kSkelDeltaTag);
    w.u16(std::uint16_t(frame_number));
    return;
  }
  for (const std::uint8_t b : kSkelMagic)
    w.u8(b);
  w.u8(kSkelVersion);
  w.u8(std::uint8_t(type));
  w.u16(0);
  w.u32(frame_number);
  w.u32(0);
}

void end_frame(std::vector<std::uint8_t>& out) {
  const bool delta = !out.empty() && out[0] == kSkelDeltaTag;
  const std::size_t header = delta ? kSkelDeltaHeaderBytes : kSkelHeaderBytes;
  if (out.size() < header || out.size() - header > kSkelMaxFrameBytes)
    throw core::Error("tiskel frame: " + std::to_string(out.size()) +
                      " bytes is more than a frame may hold");
  ByteWriter w(out);
  if (!delta)
    w.patch_u32(12, std::uint32_t(out.size() - kSkelHeaderBytes));
  w.u32(crc32_of(out));
}

QuantisedPose quantise_pose(const core::Pose& pose) {
  QuantisedPose q;
  for (int k = 0; k < 3; ++k) {
    const double v = pose.root_position_m[k] / kPositionStep;
    if (!std::isfinite(v) || std::abs(v) > 1e9)
      throw core::Error(
          "tiskel: the root position is not finite or more than 100 km from the "
          "origin");
    q.root[std::size_t(k)] = std::int32_t(std::lround(v));
  }
  q.rotations.reserve(pose.local_rotations.size());
  for (const Eigen::Quaterniond& r : pose.local_rotations) {
    Eigen::Quaterniond u = r;
    if (!u.coeffs().allFinite() || !(u.norm() > 0))
      throw core::Error("tiskel: a rotation of the pose is not a finite quaternion");
    u.normalize();
    if (u.w() < 0)
      u.coeffs() = -u.coeffs();
    q.rotations.push_back({std::int32_t(std::lround(u.x() * kRotationScale)),
                           std::int32_t(std::lround(u.y() * kRotationScale)),
                           std::int32_t(std::lround(u.z() * kRotationScale)),
                           std::int32_t(std::lround(u.w() * kRotationScale))});
  }
  return q;
}

core::Pose dequantise_pose(const QuantisedPose& q) {
  core::Pose p;
  for (int k = 0; k < 3; ++k)
    p.root_position_m[k] = q.root[std::size_t(k)] * kPositionStep;
  p.local_rotations.reserve(q.rotations.size());
  for (const auto& r : q.rotations) {
    Eigen::Quaterniond u(r[3], r[0], r[1], r[2]);
    if (u.squaredNorm() > 0)
      u.normalize();
    else
      u = Eigen::Quaterniond::Identity();
    p.local_rotations.push_back(u);
  }
  return p;
}

void write_pose(ByteWriter& w, const QuantisedPose& pose) {
  for (const std::int32_t v : pose.root)
    w.i32(v);
  for (const auto& r : pose.rotations)
    for (const std::int32_t v : r)
      w.i16(std::int16_t(v));
}

QuantisedPose read_pose(ByteReader& r, int links) {
  QuantisedPose q;
  for (auto& v : q.root)
    v = r.i32("root position");
  q.rotations.resize(std::size_t(links));
  for (auto& rot : q.rotations)
    for (auto& v : rot)
      v = r.i16("rotation");
  return q;
}

void write_skeleton(ByteWriter& w, const core::Skeleton& skeleton) {
  skeleton.validate();  // also names of at most kMaxNameBytes
  if (skeleton.size() > kMaxSkelLinks)
    throw core::Error("tiskel: the skeleton has " + std::to_string(skeleton.size()) +
                      " links; the bitstream holds at most " + std::to_string(kMaxSkelLinks));
  if (const core::Link* l = far_link(skeleton))
    throw core::Error("tiskel: " + too_far(*l));
  w.u8(std::uint8_t(skeleton.size()));
  for (const core::Link& l : skeleton.links) {
    w.u8(std::uint8_t(l.name.size()));
    w.bytes({reinterpret_cast<const std::uint8_t*>(l.name.data()), l.name.size()});
    w.u8(std::uint8_t(std::int8_t(l.parent)));
    for (int k = 0; k < 3; ++k)
      w.f32(float(l.joint_rest_m[k]));
    for (int k = 0; k < 3; ++k)
      w.f32(float(l.tip_rest_m[k]));
    w.f32(float(l.radius_m));
  }
}

core::Skeleton read_skeleton(ByteReader& r) {
  const int links = r.u8("link count");
  if (links < 1 || links > kMaxSkelLinks)
    r.fail("link count " + std::to_string(links) + " is not in 1.." +
           std::to_string(kMaxSkelLinks));
  core::Skeleton skeleton;
  skeleton.links.resize(std::size_t(links));
  for (core::Link& l : skeleton.links) {
    const std::size_t name = r.u8("link name length");
    if (name > kMaxNameBytes)
      r.fail("a link name of " + std::to_string(name) + " bytes, more than " +
             std::to_string(kMaxNameBytes));
    const auto bytes = r.bytes(name, "link name");
    l.name.assign(bytes.begin(), bytes.end());
    l.parent = std::int8_t(r.u8("link parent"));
    for (int k = 0; k < 3; ++k)
      l.joint_rest_m[k] = r.f32("joint");
    for (int k = 0; k < 3; ++k)
      l.tip_rest_m[k] = r.f32("tip");
    l.radius_m = r.f32("radius");
  }
  try {
    skeleton.validate();
  } catch (const core::Error& e) {
    r.fail(std::string("invalid skeleton: ") + e.what());
  }
  if (const core::Link* l = far_link(skeleton))
    r.fail(too_far(*l));
  return skeleton;
}

std::vector<std::uint8_t> config_frame(const core::Skeleton& skeleton, std::uint32_t frame_number) {
  std::vector<std::uint8_t> out;
  begin_frame(out, SkelFrameType::kConfig, frame_number);
  ByteWriter w(out);
  write_skeleton(w, skeleton);
  end_frame(out);
  return out;
}

std::vector<std::uint8_t> config_of_key_frame(std::span<const std::uint8_t> key_frame) {
  const SkelFrameHeader h = parse_frame_header(key_frame);
  if (h.type != SkelFrameType::kKey)
    throw core::Error("tiskel frame " + std::to_string(h.frame_number) + ": not a key frame");
  ByteReader r(frame_body(key_frame), "tiskel frame " + std::to_string(h.frame_number));
  return config_frame(read_skeleton(r), h.frame_number);
}

core::Skeleton read_config_frame(std::span<const std::uint8_t> frame) {
  const SkelFrameHeader h = parse_frame_header(frame);
  if (h.type != SkelFrameType::kConfig)
    throw core::Error("tiskel frame " + std::to_string(h.frame_number) + ": not a config frame");
  ByteReader r(frame_body(frame), "tiskel config frame " + std::to_string(h.frame_number));
  core::Skeleton skeleton = read_skeleton(r);
  if (r.remaining() != 0)
    r.fail(std::to_string(r.remaining()) + " bytes left after the skeleton");
  return skeleton;
}

// ---------------------------------------------------------------------------------------------
// Delta poses

namespace {

constexpr std::int64_t kRotationLimit = 16384;        // a component's bound
constexpr std::int64_t kPredictionLimit = 1ll << 30;  // the root's predictions are clamped here
constexpr std::int64_t kRootLimit = 1100000000;       // a decoded root beyond: corrupt
constexpr int kMaxRotationStep = 512;

std::int64_t predict(std::int64_t previous, std::int64_t before, int predictor,
                     std::int64_t limit) {
  // By the last value, or extrapolated by half or all of the last change (rounded down).
  const std::int64_t p = previous + (((previous - before) * predictor) >> 1);
  return std::clamp(p, -limit, limit);
}

// d / s rounded to the nearest, halves away from zero (s >= 1).
std::int64_t round_div(std::int64_t d, std::int64_t s) {
  return d >= 0 ? (d + s / 2) / s : -((-d + s / 2) / s);
}

int best_predictor(const PoseCoder::Link& link) {
  int best = 0;
  for (int p = 1; p < 3; ++p)
    if (link.cost[std::size_t(p)] < link.cost[std::size_t(best)])
      best = p;
  return best;
}

// After a pose: how far each predictor was from it (the decoder knows the same).
template <std::size_t N>
void update_costs(PoseCoder::Link& link, const std::array<std::int32_t, N>& previous,
                  const std::array<std::int32_t, N>& before, const std::array<std::int32_t, N>& now,
                  std::int64_t limit) {
  for (int p = 0; p < 3; ++p) {
    std::int64_t e = 0;
    for (std::size_t k = 0; k < N; ++k)
      e += std::abs(now[k] - predict(previous[k], before[k], p, limit));
    std::uint32_t& c = link.cost[std::size_t(p)];
    c = c - (c >> 2) + std::uint32_t(std::min<std::int64_t>(e, 1 << 16));
  }
}

// How far a turn of link l moves the body it carries itself: the farthest of its tip and its
// children's joints from its joint, plus its radius.
std::vector<double> reaches(const core::Skeleton& skeleton) {
  std::vector<double> reach(skeleton.links.size(), 0);
  for (std::size_t l = 0; l < reach.size(); ++l) {
    const core::Link& link = skeleton.links[l];
    reach[l] = (link.tip_rest_m - link.joint_rest_m).norm();
  }
  for (const core::Link& c : skeleton.links)
    if (c.parent >= 0) {
      const core::Link& p = skeleton.links[std::size_t(c.parent)];
      double& r = reach[std::size_t(c.parent)];
      r = std::max(r, (c.joint_rest_m - p.joint_rest_m).norm());
    }
  for (std::size_t l = 0; l < reach.size(); ++l)
    reach[l] += skeleton.links[l].radius_m;
  return reach;
}

// The pose with global rotations, quantised.
QuantisedPose global_pose(const core::Skeleton& skeleton, const core::Pose& pose) {
  core::Pose g = pose;
  g.local_rotations = core::global_rotations(skeleton, pose);
  return quantise_pose(g);
}

struct EncodingCoder {
  BinaryEncoder& e;
  int bit(int b, AdaptiveBit& c) {
    e.encode(b, c);
    return b;
  }
  std::int32_t value(std::int32_t v, SignedContext& c) {
    encode_signed(e, v, c);
    return v;
  }
};

struct DecodingCoder {
  BinaryDecoder& d;
  const ByteReader& r;
  int bit(int, AdaptiveBit& c) { return d.decode(c); }
  std::int32_t value(std::int32_t, SignedContext& c) {
    std::int32_t v = 0;
    if (!decode_signed(d, v, c))
      r.fail("a pose difference is out of range (corrupt pose)");
    return v;
  }
};

}  // namespace

void PoseCoder::reset(const core::Skeleton& skeleton, const QuantisedPose& pose,
                      int tolerance_units) {
  skeleton_ = skeleton;
  tolerance_ = std::max(1, tolerance_units);
  const std::vector<double> reach = reaches(skeleton);
  steps_.resize(reach.size());
  for (std::size_t l = 0; l < reach.size(); ++l) {
    const double s = reach[l] > 0 ? kRotationScale * tolerance_ * kPositionStep / reach[l] : 1;
    steps_[l] = int(std::clamp<double>(std::floor(s), 1, kMaxRotationStep));
  }
  previous_ = global_pose(skeleton, dequantise_pose(pose));
  before_ = previous_;
  poses_ = 1;
  links_.assign(1 + reach.size(), Link{});
}

core::Pose PoseCoder::pose() const {
  core::Pose p = dequantise_pose(previous_);
  p.local_rotations = core::local_from_global(skeleton_, p.local_rotations);
  return p;
}

template <class Coder>
void PoseCoder::code(Coder& coder, const QuantisedPose* target, const ByteReader* r) {
  QuantisedPose now = previous_;
  const bool two = poses_ >= 2;
  {
    Link& root = links_[0];
    const int p = two ? best_predictor(root) : 0;
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int64_t pred = predict(previous_.root[k], before_.root[k], p, kPredictionLimit);
      const std::int64_t d = target ? round_div(target->root[k] - pred, tolerance_) : 0;
      const std::int64_t v =
          pred + std::int64_t(coder.value(std::int32_t(d), root.values[k])) * tolerance_;
      if (r && std::abs(v) > kRootLimit)
        r->fail("the root position is out of range (corrupt pose)");
      now.root[k] = std::int32_t(v);
    }
    if (two)
      update_costs(root, previous_.root, before_.root, now.root, kPredictionLimit);
  }
  for (std::size_t l = 0; l < previous_.rotations.size(); ++l) {
    Link& link = links_[1 + l];
    const std::int64_t step = steps_[l];
    const int p = two ? best_predictor(link) : 0;
    std::array<std::int64_t, 4> pred{};
    for (std::size_t k = 0; k < 4; ++k)
      pred[k] = predict(previous_.rotations[l][k], before_.rotations[l][k], p, kRotationLimit);
    // The target, as the one of q and -q nearer the prediction, and its largest component.
    std::array<std::int64_t, 4> t{};
    int dropped = link.dropped;
    if (target) {
      std::int64_t dot = 0;
      for (std::size_t k = 0; k < 4; ++k)
        dot += pred[k] * target->rotations[l][k];
      for (std::size_t k = 0; k < 4; ++k)
        t[k] = dot < 0 ? -target->rotations[l][k] : target->rotations[l][k];
      dropped = 0;
      for (int k = 1; k < 4; ++k)
        if (std::abs(t[std::size_t(k)]) > std::abs(t[std::size_t(dropped)]))
          dropped = k;
    }
    if (coder.bit(dropped != link.dropped, link.changed_index)) {
      const int high = coder.bit(dropped >> 1, link.index[0]);
      dropped = 2 * high + coder.bit(dropped & 1, link.index[std::size_t(1 + high)]);
    }
    link.dropped = dropped;
    std::array<std::int32_t, 4>& q = now.rotations[l];
    std::int64_t squares = 0;
    std::size_t slot = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (int(k) == dropped)
        continue;
      const std::int64_t d = target ? round_div(t[k] - pred[k], step) : 0;
      const std::int64_t v =
          pred[k] + std::int64_t(coder.value(std::int32_t(d), link.values[slot++])) * step;
      q[k] = std::int32_t(std::clamp(v, -kRotationLimit, kRotationLimit));
      squares += std::int64_t(q[k]) * q[k];
    }
    const std::size_t dk = std::size_t(dropped);
    const int negative = coder.bit(target ? t[dk] < 0 : 0, link.sign[pred[dk] < 0]);
    const double rest = double(std::int64_t(kRotationScale * kRotationScale) - squares);
    const std::int32_t magnitude = std::int32_t(std::lround(std::sqrt(std::max(0.0, rest))));
    q[dk] = negative ? -magnitude : magnitude;
    if (two)
      update_costs(link, previous_.rotations[l], before_.rotations[l], q, kRotationLimit);
  }
  before_ = previous_;
  previous_ = now;
  ++poses_;
}

core::Pose PoseCoder::encode(const core::Pose& target, std::vector<std::uint8_t>& out) {
  if (target.local_rotations.size() != previous_.rotations.size())
    throw core::Error("tiskel: a pose of " + std::to_string(target.local_rotations.size()) +
                      " rotations for a skeleton of " + std::to_string(previous_.rotations.size()) +
                      " links");
  const QuantisedPose global = global_pose(skeleton_, target);
  BinaryEncoder e(out);
  EncodingCoder c{e};
  code(c, &global, nullptr);
  e.finish();
  return pose();
}

core::Pose PoseCoder::decode(std::span<const std::uint8_t> section, const ByteReader& r) {
  BinaryDecoder d(section);
  DecodingCoder c{d, r};
  code(c, nullptr, &r);
  return pose();
}

}  // namespace ti::codec
