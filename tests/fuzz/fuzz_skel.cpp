// libFuzzer target for the skeleton codec's decoder (lib/codec/skel_codec.h). The input's bytes
// are split into frames (a 4-byte little-endian length before each, so that a real key frame of
// some hundreds of kB fits; a length beyond the input takes what is left) and fed to one decoder
// in order; the CRC of each frame is made again first when the first input byte is odd, so that
// the fuzzer reaches the body parsers instead of stopping at the checksum. Bits 1-2 of the first
// byte choose the decoder's upsample (1 to 4: each option's reconstruction is fuzzed, and 1, the
// seeds', is the fastest), bit 3 its blend limit (0.02 m, or 0: no blending). Every frame must
// decode or throw core::Error; a decoded frame's cloud must have finite points and match its
// skeleton. Seeds: tests/fuzz/corpus/fuzz_skel (frames from `tiskelenc ! multifilesink`, made by
// tests/fuzz/make_corpus.sh).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "codec/skel_bitstream.h"
#include "codec/skel_codec.h"
#include "core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1)
    return 0;
  const bool reseal = data[0] & 1;
  ti::codec::SkelDecoderOptions options;
  options.upsample = 1 + ((data[0] >> 1) & 3);
  options.blend_limit_m = data[0] & 8 ? 0.0 : 0.02;
  ti::codec::SkelDecoder decoder(options);
  ti::codec::SkelDecodedFrame out;
  std::size_t at = 1;
  while (at + 4 <= size) {
    std::size_t n = 0;
    for (int i = 0; i < 4; ++i)
      n |= std::size_t(data[at + std::size_t(i)]) << (8 * i);
    at += 4;
    n = std::min(n, size - at);
    std::vector<std::uint8_t> frame(data + at, data + at + n);
    at += n;
    const std::size_t header = !frame.empty() && frame[0] == ti::codec::kSkelDeltaTag
                                   ? ti::codec::kSkelDeltaHeaderBytes
                                   : ti::codec::kSkelHeaderBytes;
    if (reseal && frame.size() >= header + ti::codec::kSkelTrailerBytes) {
      frame.resize(frame.size() - ti::codec::kSkelTrailerBytes);
      ti::codec::end_frame(frame);
    }
    try {
      if (decoder.decode(frame, out) != ti::codec::SkelDecodeStatus::kDecoded)
        continue;
    } catch (const ti::core::Error&) {
      continue;
    }
    if (!out.skeleton || out.link_transforms.size() != out.skeleton->links.size())
      __builtin_trap();
    for (const float v : out.cloud.xyz())
      if (!std::isfinite(v))
        __builtin_trap();
  }
  return 0;
}
