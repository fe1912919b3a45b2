// The frame header, the skeleton section, config frames and the pose coding of
// application/x-ti-skel, the skeleton codec's bitstream (byte-exact specification:
// docs/bitstream.md). The rest of the key and delta frame bodies is written and read by
// skel_codec.cpp.
//
// Every frame: a 16-byte header (magic "TISK", version, frame type, flags, frame number, body
// size), the body, and a CRC-32 (zlib's) of header and body. parse_frame_header() checks all of
// it, so a truncated frame or one with flipped bits is refused before its body is read.
//
// A pose is coded as integers: the root position in steps of kPositionStep (0.1 mm) and each
// link's rotation as a unit quaternion with w >= 0, each component in steps of 1 / kRotationScale.
// A key frame holds them as they are; a delta frame holds each integer's difference from a
// prediction made from the frames before it (the previous one, or the previous two extrapolated),
// as zigzag varints.
//
// Thread-safety: pure functions and value types.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "byte_io.h"
#include "core/skeleton.h"

namespace ti::codec {

inline constexpr std::array<std::uint8_t, 4> kSkelMagic = {'T', 'I', 'S', 'K'};
inline constexpr std::uint8_t kSkelVersion = 2;
inline constexpr std::size_t kSkelHeaderBytes = 16;
inline constexpr std::size_t kSkelTrailerBytes = 4;           // CRC-32
inline constexpr std::size_t kSkelMaxFrameBytes = 64u << 20;  // 64 MiB
inline constexpr double kPositionStep = 1e-4;                 // metres
inline constexpr double kRotationScale = 16383;
inline constexpr int kMaxSkelLinks = 127;
inline constexpr std::size_t kMaxNameBytes = 64;  // of a link name
// Coordinates a frame may hold, metres (a studio is a few metres across): beyond, the
// reconstruction's arithmetic could overflow.
inline constexpr double kMaxCoordinate = 1000;

// A key frame is self-contained; a delta frame needs the frames since its key frame; a config
// frame holds the stream's skeleton alone (the key frames' first section), for a receiver to
// know the topology before the next key frame (docs/rtp-payload.md sends it in-band).
enum class SkelFrameType : std::uint8_t { kKey = 0, kDelta = 1, kConfig = 2 };

struct SkelFrameHeader {
  SkelFrameType type = SkelFrameType::kKey;
  std::uint32_t frame_number = 0;  // counts every frame the encoder made, from 0
  std::size_t body_bytes = 0;
};

// Checks magic, version, type, flags, size and CRC of a whole frame; throws core::Error
// ("tiskel frame: ...") naming what is wrong.
SkelFrameHeader parse_frame_header(std::span<const std::uint8_t> frame);
// The body of a frame that parse_frame_header() accepted.
std::span<const std::uint8_t> frame_body(std::span<const std::uint8_t> frame);

// Starts a frame in `out` (cleared): the header with a placeholder size.
void begin_frame(std::vector<std::uint8_t>& out, SkelFrameType type, std::uint32_t frame_number);
// Writes the body size and appends the CRC.
void end_frame(std::vector<std::uint8_t>& out);

// The skeleton section of key and config frames: link count, then per link its name, parent,
// rest joint and tip, and radius. read_skeleton() checks it (a valid skeleton of at most
// kMaxSkelLinks links, names of at most kMaxNameBytes bytes, coordinates within
// kMaxCoordinate) and throws core::Error through the reader otherwise; write_skeleton() throws
// core::Error for a skeleton read_skeleton() would refuse.
void write_skeleton(ByteWriter& w, const core::Skeleton& skeleton);
core::Skeleton read_skeleton(ByteReader& r);

// The config frame of `skeleton`, numbered `frame_number` (the frame it comes before).
std::vector<std::uint8_t> config_frame(const core::Skeleton& skeleton, std::uint32_t frame_number);
// The config frame for a key frame: its skeleton section, the same number. Throws core::Error
// for a frame that is not a well-formed key frame.
std::vector<std::uint8_t> config_of_key_frame(std::span<const std::uint8_t> key_frame);
// The skeleton of a config frame; throws core::Error for anything else.
core::Skeleton read_config_frame(std::span<const std::uint8_t> frame);

struct QuantisedPose {
  std::array<std::int32_t, 3> root{};
  std::vector<std::array<std::int32_t, 4>> rotations;  // x, y, z, w per link
  friend bool operator==(const QuantisedPose&, const QuantisedPose&) = default;
};

// Throws core::Error when a value is not finite or the root lies beyond +-100 km (so that the
// differences of two frames' integers fit an int32).
QuantisedPose quantise_pose(const core::Pose& pose);
// The pose a decoder reconstructs (quaternions normalised; a zero one becomes the identity).
core::Pose dequantise_pose(const QuantisedPose& q);

void write_pose(ByteWriter& w, const QuantisedPose& pose);
QuantisedPose read_pose(ByteReader& r, int links);

// Delta coding: `mode` 0 predicts every integer by the previous frame's, 1 by the previous two
// extrapolated (2 previous - the one before; needs `before`).
void write_pose_delta(ByteWriter& w, const QuantisedPose& pose, const QuantisedPose& previous,
                      const QuantisedPose* before, std::uint8_t mode);
QuantisedPose read_pose_delta(ByteReader& r, const QuantisedPose& previous,
                              const QuantisedPose* before, std::uint8_t mode);

}  // namespace ti::codec
