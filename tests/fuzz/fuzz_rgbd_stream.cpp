// libFuzzer target for the stateful rgbd-rlez coder (lib/codec/rgbd_rlez.h): one RgbdRlezDecoder
// and one RgbdRlezEncoder reused over a stream of frames, as tirgbddec and tirgbdenc use them,
// against the one-shot functions, which start from nothing every time.
//
// The input is a sequence of records: a control byte, the width and the height (one byte each,
// 0 read as 1), a 4-byte little-endian length (a length beyond the input takes what is left) and
// that many bytes. Control bit 0: the bytes are a payload, or a body that gets a header and a
// zlib stream around it (so that the run, residual and colour parsers are reached without the
// fuzzer finding zlib streams); bits 1-2: the flags of that header; bit 3: decode into a fresh
// frame instead of the last one; bit 4: into a frame that wraps a larger image (row strides
// beyond the width); bit 5: encode with zlib's LZ77 strategy instead of RLE; bits 6-7: the
// encoder's level.
//
// Every frame must decode as the one-shot decoder decodes it (both refuse it, or both give the
// same pixels), whatever the decoder saw before, partial frames left by refused payloads included;
// a decoded frame encoded by the reused encoder must give the one-shot encoder's bytes, and those
// must decode back to the same pixels.
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <optional>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "core/error.h"
#include "same_rgbd.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

using ti::fuzz::same;

// A payload around `body`: the header's depth pixel count from the body's first two bytes.
Bytes wrap_body(const std::uint8_t* body, std::size_t n, int w, int h, std::uint8_t flags) {
  const std::uint32_t depth =
      n >= 2 ? std::uint32_t(body[0] | body[1] << 8) % std::uint32_t(w * h + 1) : 0;
  // Magic, version, flags, two reserved bytes, width and height (16 bits each), then the
  // depth pixel count and the body size (32 bits each), all little-endian.
  Bytes payload = {'T', 'I', 'R', 'Z', ti::codec::kRgbdRlezVersion, flags, 0, 0};
  for (int v : {w, h})
    for (int i = 0; i < 2; ++i)
      payload.push_back(std::uint8_t(v >> (8 * i)));
  for (std::uint32_t v : {depth, std::uint32_t(n)})
    for (int i = 0; i < 4; ++i)
      payload.push_back(std::uint8_t(v >> (8 * i)));
  uLongf z = compressBound(uLong(n));
  payload.resize(ti::codec::kRgbdRlezHeaderSize + z);
  if (compress2(payload.data() + ti::codec::kRgbdRlezHeaderSize, &z, body, uLong(n), 1) != Z_OK)
    __builtin_trap();
  payload.resize(ti::codec::kRgbdRlezHeaderSize + z);
  return payload;
}

std::optional<ti::core::RgbdFrame> decode_once(const Bytes& payload, int w, int h) {
  try {
    return ti::codec::decode_rgbd_rlez(payload, w, h);
  } catch (const ti::core::Error&) {
    return std::nullopt;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ti::codec::RgbdRlezDecoder decoder;
  ti::codec::RgbdRlezEncoder encoder;
  ti::core::RgbdFrame out;
  cv::Mat depth_store, colour_store;  // what a wrapping frame points into
  Bytes encoded;
  std::size_t at = 0;
  while (at + 7 <= size) {
    const std::uint8_t control = data[at];
    const int w = std::max<int>(1, data[at + 1]), h = std::max<int>(1, data[at + 2]);
    std::size_t n = 0;
    for (int i = 0; i < 4; ++i)
      n |= std::size_t(data[at + 3 + std::size_t(i)]) << (8 * i);
    at += 7;
    n = std::min(n, size - at);
    const std::uint8_t* bytes = data + at;
    at += n;
    const Bytes payload = control & 1 ? wrap_body(bytes, n, w, h, std::uint8_t(control >> 1 & 3))
                                      : Bytes(bytes, bytes + n);
    if (control & 8) {
      out = {};
    } else if (control & 16) {
      depth_store.create(h + 1, w + 3, CV_16UC1);
      colour_store.create(h + 2, w + 1, CV_8UC3);
      out.depth_mm = depth_store(cv::Rect(2, 1, w, h));
      out.colour = colour_store(cv::Rect(1, 0, w, h));
    }
    const std::optional<ti::core::RgbdFrame> expected = decode_once(payload, w, h);
    bool decoded = true;
    try {
      decoder.decode(payload, w, h, out);
    } catch (const ti::core::Error&) {
      decoded = false;
    }
    if (decoded != expected.has_value())
      __builtin_trap();
    if (!decoded)
      continue;
    if (!same(out, *expected))
      __builtin_trap();
    const ti::codec::RgbdRlezOptions options{
        .level = control >> 6,
        .strategy = control & 32 ? ti::codec::RlezStrategy::kLz77 : ti::codec::RlezStrategy::kRle};
    encoder.set_options(options);
    encoder.encode(out, encoded);
    if (encoded != ti::codec::encode_rgbd_rlez(out, options))
      __builtin_trap();
    const std::optional<ti::core::RgbdFrame> back = decode_once(encoded, w, h);
    if (!back || !same(*back, out))
      __builtin_trap();
  }
  return 0;
}
