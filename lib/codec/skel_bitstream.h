// The frame header, the skeleton section, config frames and the pose coding of
// application/x-ti-skel, the skeleton codec's bitstream (byte-exact specification:
// docs/bitstream.md). The rest of the key and delta frame bodies is written and read by
// skel_encoder.cpp and skel_decoder.cpp.
//
// Key and config frames: a 16-byte header (magic "TISK", version, frame type, flags, frame
// number, body size), the body, and a CRC-32 (zlib's) of header and body. Delta frames, which
// are most of a stream and at motion only a few tens of bytes, have a 3-byte header instead (a
// tag with the version in it and the low 16 bits of the frame number) and the CRC; their body
// is the rest. parse_frame_header() checks all of it, so a truncated frame or one with flipped
// bits is refused before its body is read.
//
// A pose is coded as integers: the root position in steps of kPositionStep (0.1 mm) and each
// link's rotation as a unit quaternion, each component in steps of 1 / kRotationScale. A key
// frame holds them as they are (w >= 0); a delta frame codes them with PoseCoder: predicted from
// the frames before, the differences quantised to a tolerance and arithmetic-coded.
//
// Thread-safety: pure functions and value types.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "binary_coder.h"
#include "byte_io.h"
#include "core/skeleton.h"

namespace ti::codec {

inline constexpr std::array<std::uint8_t, 4> kSkelMagic = {'T', 'I', 'S', 'K'};
inline constexpr std::uint8_t kSkelVersion = 3;
inline constexpr std::size_t kSkelHeaderBytes = 16;  // key and config frames
// A delta frame's first byte (0xD0 + the version; never a magic's 'T') and header size.
inline constexpr std::uint8_t kSkelDeltaTag = 0xd0 + kSkelVersion;
inline constexpr std::size_t kSkelDeltaHeaderBytes = 3;
inline constexpr std::size_t kSkelTrailerBytes = 4;           // CRC-32
inline constexpr std::size_t kSkelMaxFrameBytes = 64u << 20;  // 64 MiB
inline constexpr double kPositionStep = 1e-4;                 // metres
inline constexpr double kRotationScale = 16383;
inline constexpr int kMaxSkelLinks = 127;
inline constexpr std::size_t kMaxNameBytes = core::kMaxLinkNameBytes;  // of a link name
// Coordinates a frame may hold, metres (a studio is a few metres across): beyond, the
// reconstruction's arithmetic could overflow.
inline constexpr double kMaxCoordinate = 1000;

// A key frame is self-contained; a delta frame needs the frames since its key frame; a config
// frame holds the stream's skeleton alone (the key frames' first section), for a receiver to
// know the topology before the next key frame (docs/rtp-payload.md sends it in-band).
enum class SkelFrameType : std::uint8_t { kKey = 0, kDelta = 1, kConfig = 2 };

struct SkelFrameHeader {
  SkelFrameType type = SkelFrameType::kKey;
  // Counts every frame the encoder made, from 0; of a delta frame only the low 16 bits.
  std::uint32_t frame_number = 0;
  std::size_t header_bytes = kSkelHeaderBytes;
  std::size_t body_bytes = 0;
};

// Checks magic, version, type, flags, size and CRC of a whole frame; throws core::Error
// ("tiskel frame: ...") naming what is wrong.
SkelFrameHeader parse_frame_header(std::span<const std::uint8_t> frame);
// The body of a frame that parse_frame_header() accepted.
std::span<const std::uint8_t> frame_body(std::span<const std::uint8_t> frame);

// Starts a frame in `out` (cleared): the header (of a key or config frame with a placeholder
// size).
void begin_frame(std::vector<std::uint8_t>& out, SkelFrameType type, std::uint32_t frame_number);
// Writes the body size (key and config frames) and appends the CRC.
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

// A key frame's pose: the integers as they are.
void write_pose(ByteWriter& w, const QuantisedPose& pose);
QuantisedPose read_pose(ByteReader& r, int links);

// The delta frames' poses (docs/bitstream.md, "Pose coding"). Both ends hold one, reset at each
// key frame; it keeps the poses it coded and the statistics its arithmetic coder learnt since.
// It codes each link's global rotation (world from rest: a limb's garbage twist that its child
// undoes costs the child nothing) and the root position. Each integer is predicted from the last
// two poses (by the last, or extrapolated by half or all of the last change: per link the
// predictor that did best lately, so that no bits say which), the difference quantised to a step
// that moves the link's farthest point (its tip, its children's joints, its surface) by about the
// tolerance, and coded with contexts per link and component. A rotation is coded by three of its
// components: the largest is left out and rebuilt from the unit norm, with its sign.
class PoseCoder {
 public:
  // After a key frame of `skeleton` with `pose`; `tolerance_units` in kPositionStep (>= 1).
  void reset(const core::Skeleton& skeleton, const QuantisedPose& pose, int tolerance_units);
  // Appends the section coding `target` to `out` and returns the pose the decoder rebuilds, which
  // the coder keeps as the last. Throws core::Error for a pose that does not fit the skeleton or
  // is not finite.
  core::Pose encode(const core::Pose& target, std::vector<std::uint8_t>& out);
  // The next pose from its section; throws core::Error through `r` (for its name) when the bits
  // cannot be a pose. After a throw the coder needs reset().
  core::Pose decode(std::span<const std::uint8_t> section, const ByteReader& r);

  int tolerance_units() const { return tolerance_; }
  // The step of link l's rotation components (in 1 / kRotationScale) and of the root position
  // (in kPositionStep).
  int rotation_step(int l) const { return steps_[std::size_t(l)]; }
  int position_step() const { return tolerance_; }

  // What the coder learnt of one link (or of the root position): the contexts of its three
  // coded components, of which component was left out and of that one's sign, and how well
  // each predictor did lately.
  struct Link {
    std::array<SignedContext, 3> values{};
    AdaptiveBit changed_index;
    std::array<AdaptiveBit, 3> index{};
    std::array<AdaptiveBit, 2> sign{};
    std::array<std::uint32_t, 3> cost{};
    int dropped = 3;  // w
  };

 private:
  template <class Coder>
  void code(Coder& coder, const QuantisedPose* target, const ByteReader* r);
  core::Pose pose() const;  // the last one, local rotations

  core::Skeleton skeleton_;
  int tolerance_ = 1;
  std::vector<int> steps_;
  QuantisedPose previous_, before_;  // global rotations
  int poses_ = 0;                    // since the key frame, the key frame's included
  std::vector<Link> links_;          // the root position first, then one per link
};

}  // namespace ti::codec
