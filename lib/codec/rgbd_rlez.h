// Lossless coding of one cluster's depth + colour frame (core::RgbdFrame) for the link from a
// cluster to the fusion machine: the payload of video/x-ti-rgbd-rlez, as the original system
// sent it (run lengths of the pixels with and without depth, then zlib).
//
// A payload is a 20-byte header (magic "TIRZ", version, flags, size, depth pixel count, body
// size) and one zlib stream of the body: the run lengths of alternating no-depth / depth pixels
// in raster order, the depth of the depth pixels as prediction residuals (median edge detector
// over the left, upper and upper-left depth pixels), their colour (predicted the same way, green
// subtracted), and the colour of the no-depth pixels only when any is not black. Byte-exact
// specification: docs/rgbd-rlez.md. Every frame is self-contained (no state between frames) and
// comes back bit for bit.
//
// The decoder accepts any bytes: a truncated, corrupt or lying payload throws core::Error naming
// the problem; it never reads out of bounds, and it allocates no more than the frame's size
// allows (the body is bounded by the width and height it is told, and by what the compressed
// bytes can inflate to).
//
// Thread-safety: the free functions are reentrant; one RgbdRlezEncoder / RgbdRlezDecoder
// belongs to one thread at a time (they keep scratch buffers and a zlib stream between frames).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/rgbd_frame.h"

namespace ti::codec {

// How zlib looks for repeats. On depth maps and camera colour (after prediction) kRle, repeats
// of the previous byte only, is both the fastest and the smallest (docs/rgbd-rlez.md,
// "Choices"); kLz77 is zlib's full string matching at `level`: slower, and on the studio's
// frames no smaller even at level 9.
enum class RlezStrategy { kRle, kLz77 };

struct RgbdRlezOptions {
  int level = 1;  // zlib level 0 (stored, no compression) .. 9; kRle ignores values above 0
  RlezStrategy strategy = RlezStrategy::kRle;
};

inline constexpr std::size_t kRgbdRlezHeaderSize = 20;
inline constexpr std::uint8_t kRgbdRlezVersion = 1;
// Flag bit 0: the colour of the no-depth pixels is in the body (else they are all black).
inline constexpr std::uint8_t kRgbdRlezFlagBackgroundColour = 0x01;

struct RgbdRlezHeader {
  int width = 0, height = 0;
  std::uint8_t flags = 0;
  std::uint32_t depth_pixels = 0;  // pixels with depth (non-zero)
  std::uint32_t body_size = 0;     // bytes the zlib stream inflates to
  bool has_background_colour() const { return flags & kRgbdRlezFlagBackgroundColour; }
};

// Reads and checks the header of a payload: magic, version, flags, sizes and the body size
// against the limits the frame size and the compressed size allow. Throws core::Error.
RgbdRlezHeader parse_rgbd_rlez_header(std::span<const std::uint8_t> payload);

class RgbdRlezEncoder {
 public:
  // Throws core::Error for a level outside 0..9.
  explicit RgbdRlezEncoder(const RgbdRlezOptions& options = {});
  ~RgbdRlezEncoder();
  RgbdRlezEncoder(const RgbdRlezEncoder&) = delete;
  RgbdRlezEncoder& operator=(const RgbdRlezEncoder&) = delete;

  const RgbdRlezOptions& options() const { return options_; }
  void set_options(const RgbdRlezOptions& options);

  // Encodes `frame` into `out` (resized to the payload; its capacity is reused). Any strides.
  // Throws core::Error when the frame is invalid (types, sizes, width or height outside
  // 1..65535).
  void encode(const core::RgbdFrame& frame, std::vector<std::uint8_t>& out);

 private:
  struct Zlib;
  RgbdRlezOptions options_;
  std::unique_ptr<Zlib> zlib_;
  // Body sections, reused between frames.
  std::vector<std::uint8_t> runs_, depth_, colour_, background_;
};

class RgbdRlezDecoder {
 public:
  RgbdRlezDecoder();
  ~RgbdRlezDecoder();
  RgbdRlezDecoder(const RgbdRlezDecoder&) = delete;
  RgbdRlezDecoder& operator=(const RgbdRlezDecoder&) = delete;

  // Decodes a payload that must hold a `width` x `height` frame (the size from the caps). `out`
  // is written in place when its images already have that size and the right types (e.g.
  // wrapping an output buffer, any strides), else allocated. Throws core::Error naming the
  // problem; `out` may then hold a partial frame.
  void decode(std::span<const std::uint8_t> payload, int width, int height, core::RgbdFrame& out);

 private:
  struct Zlib;
  std::unique_ptr<Zlib> zlib_;
  std::vector<std::uint8_t> body_;
};

// One-shot forms of the above.
std::vector<std::uint8_t> encode_rgbd_rlez(const core::RgbdFrame& frame,
                                           const RgbdRlezOptions& options = {});
core::RgbdFrame decode_rgbd_rlez(std::span<const std::uint8_t> payload, int width, int height);

}  // namespace ti::codec
