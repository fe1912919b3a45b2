// Still-image coding of the skeleton codec's grid maps: PNG (libpng) for radii and radius
// residuals, which must come back exactly, and JPEG (libjpeg-turbo) for colours and colour
// residuals, which may lose a little.
//
// The decoders are told what they must find (size, bit depth) and throw core::Error when the
// bytes say otherwise, are truncated or corrupt; they never write past the output they are given.
// A corrupt JPEG is refused rather than decoded to a part-grey picture: libjpeg-turbo's warnings
// count as errors.
//
// Thread-safety: the PNG functions are reentrant; a JpegCoder belongs to one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace ti::codec {

struct PngOptions {
  int level = 3;       // zlib level, 0..9
  bool paeth = false;  // also try the Paeth filter (smaller for smooth maps, slower)
};

// Appends to `out` a greyscale PNG of `width` x `height` samples, row after row. `bit_depth` 8:
// `samples8` is used; 16: `samples16` (host order). Throws core::Error on a size mismatch or a
// libpng failure.
void encode_png_gray8(std::span<const std::uint8_t> samples, int width, int height,
                      std::vector<std::uint8_t>& out, const PngOptions& options = {});
void encode_png_gray16(std::span<const std::uint16_t> samples, int width, int height,
                       std::vector<std::uint8_t>& out, const PngOptions& options = {});

// Decodes a greyscale PNG that must be `width` x `height` at 8 (16) bits into `out`, which must
// hold width * height samples. Throws core::Error naming what is wrong.
void decode_png_gray8(std::span<const std::uint8_t> png, int width, int height,
                      std::span<std::uint8_t> out);
void decode_png_gray16(std::span<const std::uint8_t> png, int width, int height,
                       std::span<std::uint16_t> out);

// JPEG coding of RGB images, with 4:2:0 chroma subsampling, and of greyscale images.
class JpegCoder {
 public:
  JpegCoder();
  ~JpegCoder();
  JpegCoder(const JpegCoder&) = delete;
  JpegCoder& operator=(const JpegCoder&) = delete;

  // Appends to `out` a JPEG of `rgb` (width * height * 3 bytes). quality 1..100. Throws
  // core::Error.
  void encode(std::span<const std::uint8_t> rgb, int width, int height, int quality,
              std::vector<std::uint8_t>& out);
  // Decodes a JPEG that must be `width` x `height` into `rgb` (width * height * 3 bytes).
  // Throws core::Error.
  void decode(std::span<const std::uint8_t> jpeg, int width, int height,
              std::span<std::uint8_t> rgb);
  // The same for one channel (width * height bytes); decode_gray refuses a colour JPEG.
  void encode_gray(std::span<const std::uint8_t> grey, int width, int height, int quality,
                   std::vector<std::uint8_t>& out);
  void decode_gray(std::span<const std::uint8_t> jpeg, int width, int height,
                   std::span<std::uint8_t> grey);

 private:
  void compress(std::span<const std::uint8_t> pixels, int channels, int width, int height,
                int quality, std::vector<std::uint8_t>& out);
  void decompress(std::span<const std::uint8_t> jpeg, int channels, int width, int height,
                  std::span<std::uint8_t> pixels);

  void* compressor_ = nullptr;    // tjhandle
  void* decompressor_ = nullptr;  // tjhandle
};

}  // namespace ti::codec
