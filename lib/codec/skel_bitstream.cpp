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

std::int32_t predict(std::int32_t previous, const std::int32_t* before, std::uint8_t mode) {
  if (mode == 1 && before) {
    const std::int64_t p = 2 * std::int64_t(previous) - *before;
    return std::int32_t(std::clamp<std::int64_t>(p, INT32_MIN / 2, INT32_MAX / 2));
  }
  return previous;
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

SkelFrameHeader parse_frame_header(std::span<const std::uint8_t> frame) {
  ByteReader r(frame, "tiskel frame");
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
  SkelFrameHeader h;
  const std::uint8_t type = r.u8("type");
  if (type > 2)
    r.fail("unknown frame type " + std::to_string(type));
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
  const std::size_t end = frame.size() - kSkelTrailerBytes;
  ByteReader t(frame.subspan(end), "tiskel frame");
  if (t.u32("crc") != crc32_of(frame.first(end)))
    r.fail("CRC mismatch (corrupt frame)");
  return h;
}

std::span<const std::uint8_t> frame_body(std::span<const std::uint8_t> frame) {
  return frame.subspan(kSkelHeaderBytes, frame.size() - kSkelHeaderBytes - kSkelTrailerBytes);
}

void begin_frame(std::vector<std::uint8_t>& out, SkelFrameType type, std::uint32_t frame_number) {
  out.clear();
  ByteWriter w(out);
  for (const std::uint8_t b : kSkelMagic)
    w.u8(b);
  w.u8(kSkelVersion);
  w.u8(std::uint8_t(type));
  w.u16(0);
  w.u32(frame_number);
  w.u32(0);
}

void end_frame(std::vector<std::uint8_t>& out) {
  if (out.size() < kSkelHeaderBytes || out.size() - kSkelHeaderBytes > kSkelMaxFrameBytes)
    throw core::Error("tiskel frame: " + std::to_string(out.size()) +
                      " bytes is more than a frame may hold");
  ByteWriter w(out);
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

void write_pose_delta(ByteWriter& w, const QuantisedPose& pose, const QuantisedPose& previous,
                      const QuantisedPose* before, std::uint8_t mode) {
  for (std::size_t k = 0; k < 3; ++k)
    w.svarint(pose.root[k] - predict(previous.root[k], before ? &before->root[k] : nullptr, mode));
  for (std::size_t l = 0; l < pose.rotations.size(); ++l)
    for (std::size_t k = 0; k < 4; ++k)
      w.svarint(pose.rotations[l][k] - predict(previous.rotations[l][k],
                                               before ? &before->rotations[l][k] : nullptr, mode));
}

QuantisedPose read_pose_delta(ByteReader& r, const QuantisedPose& previous,
                              const QuantisedPose* before, std::uint8_t mode) {
  QuantisedPose q = previous;
  for (std::size_t k = 0; k < 3; ++k)
    q.root[k] = std::int32_t(std::int64_t(r.svarint("root position")) +
                             predict(previous.root[k], before ? &before->root[k] : nullptr, mode));
  for (std::size_t l = 0; l < q.rotations.size(); ++l)
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int64_t v =
          std::int64_t(r.svarint("rotation")) +
          predict(previous.rotations[l][k], before ? &before->rotations[l][k] : nullptr, mode);
      if (v < -kRotationScale - 1 || v > kRotationScale + 1)
        r.fail("a rotation component is out of range (corrupt pose)");
      q.rotations[l][k] = std::int32_t(v);
    }
  return q;
}

void write_skeleton(ByteWriter& w, const core::Skeleton& skeleton) {
  skeleton.validate();
  if (skeleton.size() > kMaxSkelLinks)
    throw core::Error("tiskel: the skeleton has " + std::to_string(skeleton.size()) +
                      " links; the bitstream holds at most " + std::to_string(kMaxSkelLinks));
  for (const core::Link& l : skeleton.links)
    if (l.name.size() > kMaxNameBytes)
      throw core::Error("tiskel: link name '" + l.name + "' is longer than " +
                        std::to_string(kMaxNameBytes) + " bytes");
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

}  // namespace ti::codec
