// libFuzzer target for the rgbd-rlez decoder (lib/codec/rgbd_rlez.h). The first byte picks what
// the rest of the input is:
// - mode 0: a payload, decoded at a size from bytes 1-2; a frame that decodes must have that size
//   and must come back unchanged through the encoder and decoder;
// - mode 1: a body (the inflated part) with a header made from bytes 1-6 and zlib around it, so
//   that the fuzzer reaches the run, residual and colour parsers without having to find zlib
//   streams; the same checks;
// - mode 2: a frame, filled from the bytes, that must round-trip bit for bit.
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "core/error.h"
#include "same_rgbd.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

using ti::fuzz::same;

void check_decoded(const Bytes& payload, int w, int h) {
  ti::core::RgbdFrame frame;
  try {
    frame = ti::codec::decode_rgbd_rlez(payload, w, h);
  } catch (const ti::core::Error&) {
    return;
  }
  if (frame.width() != w || frame.height() != h)
    __builtin_trap();
  const ti::core::RgbdFrame again =
      ti::codec::decode_rgbd_rlez(ti::codec::encode_rgbd_rlez(frame), w, h);
  if (!same(frame, again))
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3)
    return 0;
  const int mode = data[0] % 3;
  const int w = 1 + data[1] % 32, h = 1 + data[2] % 32;
  if (mode == 0) {
    check_decoded(Bytes(data + 3, data + size), w, h);
  } else if (mode == 1) {
    if (size < 7)
      return 0;
    const std::uint8_t flags = data[3] & 3;  // bit 1 is unknown: must be refused
    const std::uint32_t depth = std::uint32_t(data[4] | data[5] << 8) % std::uint32_t(w * h + 2);
    const Bytes body(data + 7, data + size);
    const std::uint32_t body_size = std::uint32_t(body.size()) + (data[6] % 4 == 0 ? 1 : 0);
    Bytes payload = {'T', 'I', 'R', 'Z', 1, flags, 0, 0, std::uint8_t(w), 0, std::uint8_t(h), 0};
    for (std::uint32_t v : {depth, body_size})
      for (int i = 0; i < 4; ++i)
        payload.push_back(std::uint8_t(v >> (8 * i)));
    uLongf n = compressBound(uLong(body.size()));
    payload.resize(payload.size() + n);
    if (compress2(payload.data() + 20, &n, body.data(), uLong(body.size()), 1) != Z_OK)
      __builtin_trap();
    payload.resize(20 + n);
    check_decoded(payload, w, h);
  } else {
    ti::core::RgbdFrame frame(w, h);
    const std::uint8_t* p = data + 3;
    const std::uint8_t* end = data + size;
    for (int y = 0; y < h && p < end; ++y)
      for (int x = 0; x < w && p < end; ++x) {
        // A control byte: depth or not, colour or not, then the values.
        const std::uint8_t c = *p++;
        if ((c & 1) && end - p >= 2) {
          frame.depth_mm.at<std::uint16_t>(y, x) = std::uint16_t(p[0] | p[1] << 8);
          p += 2;
        }
        if ((c & 2) && end - p >= 3) {
          std::memcpy(frame.colour.ptr(y, x), p, 3);
          p += 3;
        }
      }
    const ti::codec::RgbdRlezOptions options{.level = data[0] / 3 % 10,
                                             .strategy = data[0] & 0x80
                                                             ? ti::codec::RlezStrategy::kLz77
                                                             : ti::codec::RlezStrategy::kRle};
    const Bytes payload = ti::codec::encode_rgbd_rlez(frame, options);
    if (!same(frame, ti::codec::decode_rgbd_rlez(payload, w, h)))
      __builtin_trap();
  }
  return 0;
}
