#include "image_coding.h"

#include <png.h>
#include <turbojpeg.h>

#include <bit>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>

#include "core/error.h"

namespace ti::codec {
namespace {

static_assert(std::endian::native == std::endian::little,
              "16-bit samples are swapped for PNG as little-endian");

// libpng reports errors through these; the message is kept for the exception thrown after the
// longjmp back into the calling function (which holds no object with a destructor across it).
struct PngContext {
  char message[200] = "unknown error";
  std::vector<std::uint8_t>* out = nullptr;  // writing
  std::span<const std::uint8_t> in;          // reading
  std::size_t position = 0;
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* ctx = static_cast<PngContext*>(png_get_error_ptr(png));
  std::snprintf(ctx->message, sizeof ctx->message, "%s", message ? message : "error");
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

void on_png_write(png_structp png, png_bytep data, png_size_t n) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  bool failed = false;
  try {
    ctx->out->insert(ctx->out->end(), data, data + n);
  } catch (...) {  // no exception may cross libpng's C frames
    failed = true;
  }
  if (failed)
    png_error(png, "out of memory");
}

void on_png_flush(png_structp) {}

void on_png_read(png_structp png, png_bytep data, png_size_t n) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  if (n > ctx->in.size() - ctx->position)
    png_error(png, "truncated");
  std::memcpy(data, ctx->in.data() + ctx->position, n);
  ctx->position += n;
}

void check_size(int width, int height, std::size_t samples, const char* what) {
  if (width < 1 || height < 1 || width > 65535 || height > 65535 ||
      samples != std::size_t(width) * std::size_t(height))
    throw core::Error(std::string(what) + ": " + std::to_string(samples) +
                      " samples do not make a " + std::to_string(width) + "x" +
                      std::to_string(height) + " image");
}

// `ctx` belongs to the caller: it changes between setjmp and longjmp, so it must not be a local
// of the function that calls setjmp.
void encode_png(const std::uint8_t* samples, int width, int height, int bit_depth,
                std::vector<std::uint8_t>& out, const PngOptions& options, PngContext& ctx) {
  if (options.level < 0 || options.level > 9)
    throw core::Error("png: zlib level " + std::to_string(options.level) + " is not in 0..9");
  ctx.out = &out;
  const std::size_t row_bytes = std::size_t(width) * std::size_t(bit_depth / 8);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[std::size_t(y)] = const_cast<png_bytep>(samples + std::size_t(y) * row_bytes);
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
  if (!png)
    throw core::Error("png: cannot create a writer");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw core::Error("png: cannot create a writer");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw core::Error(std::string("png: cannot encode: ") + ctx.message);
  }
  png_set_write_fn(png, &ctx, on_png_write, on_png_flush);
  png_set_compression_level(png, options.level);
  png_set_filter(png, PNG_FILTER_TYPE_BASE,
                 PNG_FILTER_SUB | PNG_FILTER_UP | (options.paeth ? PNG_FILTER_PAETH : 0));
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), bit_depth, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_write_info(png, info);
  if (bit_depth == 16)
    png_set_swap(png);  // samples are little-endian in memory, PNG is big-endian
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

void decode_png(std::span<const std::uint8_t> bytes, int width, int height, int bit_depth,
                std::uint8_t* out, PngContext& ctx) {
  ctx.in = bytes;
  const std::size_t row_bytes = std::size_t(width) * std::size_t(bit_depth / 8);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[std::size_t(y)] = out + std::size_t(y) * row_bytes;
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0)
    throw core::Error("png: not a PNG image");
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
  if (!png)
    throw core::Error("png: cannot create a reader");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw core::Error("png: cannot create a reader");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw core::Error(std::string("png: cannot decode: ") + ctx.message);
  }
  png_set_read_fn(png, &ctx, on_png_read);
  png_set_user_limits(png, 65535, 65535);
  png_set_chunk_malloc_max(png, 64u << 20);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), colour = png_get_color_type(png, info);
  if (w != png_uint_32(width) || h != png_uint_32(height) || depth != bit_depth ||
      colour != PNG_COLOR_TYPE_GRAY || png_get_interlace_type(png, info) != PNG_INTERLACE_NONE) {
    char message[sizeof ctx.message];
    std::snprintf(message, sizeof message,
                  "the image is %ux%u, %d-bit, colour type %d; expected %dx%d %d-bit greyscale",
                  unsigned(w), unsigned(h), depth, colour, width, height, bit_depth);
    png_error(png, message);
  }
  if (bit_depth == 16)
    png_set_swap(png);
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
}

}  // namespace

void encode_png_gray8(std::span<const std::uint8_t> samples, int width, int height,
                      std::vector<std::uint8_t>& out, const PngOptions& options) {
  check_size(width, height, samples.size(), "png");
  PngContext ctx;
  encode_png(samples.data(), width, height, 8, out, options, ctx);
}

void encode_png_gray16(std::span<const std::uint16_t> samples, int width, int height,
                       std::vector<std::uint8_t>& out, const PngOptions& options) {
  check_size(width, height, samples.size(), "png");
  PngContext ctx;
  encode_png(reinterpret_cast<const std::uint8_t*>(samples.data()), width, height, 16, out, options,
             ctx);
}

void decode_png_gray8(std::span<const std::uint8_t> png, int width, int height,
                      std::span<std::uint8_t> out) {
  check_size(width, height, out.size(), "png");
  PngContext ctx;
  decode_png(png, width, height, 8, out.data(), ctx);
}

void decode_png_gray16(std::span<const std::uint8_t> png, int width, int height,
                       std::span<std::uint16_t> out) {
  check_size(width, height, out.size(), "png");
  PngContext ctx;
  decode_png(png, width, height, 16, reinterpret_cast<std::uint8_t*>(out.data()), ctx);
}

JpegCoder::JpegCoder() {
  compressor_ = tjInitCompress();
  decompressor_ = tjInitDecompress();
  if (!compressor_ || !decompressor_) {
    if (compressor_)
      tjDestroy(compressor_);
    if (decompressor_)
      tjDestroy(decompressor_);
    throw core::Error("jpeg: cannot initialise libjpeg-turbo");
  }
}

JpegCoder::~JpegCoder() {
  tjDestroy(compressor_);
  tjDestroy(decompressor_);
}

void JpegCoder::compress(std::span<const std::uint8_t> pixels, int channels, int width, int height,
                         int quality, std::vector<std::uint8_t>& out) {
  const char* what = channels == 3 ? "RGB" : "greyscale";
  if (pixels.size() % std::size_t(channels) != 0)
    throw core::Error("jpeg: " + std::to_string(pixels.size()) + " bytes are not " + what +
                      " samples");
  check_size(width, height, pixels.size() / std::size_t(channels), "jpeg");
  if (quality < 1 || quality > 100)
    throw core::Error("jpeg: quality " + std::to_string(quality) + " is not in 1..100");
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  if (tjCompress2(compressor_, pixels.data(), width, width * channels, height,
                  channels == 3 ? TJPF_RGB : TJPF_GRAY, &jpeg, &size,
                  channels == 3 ? TJSAMP_420 : TJSAMP_GRAY, quality, 0) != 0) {
    const std::string message = tjGetErrorStr2(compressor_);
    tjFree(jpeg);
    throw core::Error("jpeg: cannot encode: " + message);
  }
  out.insert(out.end(), jpeg, jpeg + size);
  tjFree(jpeg);
}

void JpegCoder::decompress(std::span<const std::uint8_t> jpeg, int channels, int width, int height,
                           std::span<std::uint8_t> pixels) {
  if (pixels.size() % std::size_t(channels) != 0)
    throw core::Error("jpeg: " + std::to_string(pixels.size()) + " bytes are not " +
                      (channels == 3 ? "RGB" : "greyscale") + " samples");
  check_size(width, height, pixels.size() / std::size_t(channels), "jpeg");
  int w = 0, h = 0, subsampling = 0, colourspace = 0;
  if (jpeg.empty() || tjDecompressHeader3(decompressor_, jpeg.data(), (unsigned long)jpeg.size(),
                                          &w, &h, &subsampling, &colourspace) != 0)
    throw core::Error(std::string("jpeg: not a JPEG image: ") + tjGetErrorStr2(decompressor_));
  if (w != width || h != height)
    throw core::Error("jpeg: the image is " + std::to_string(w) + "x" + std::to_string(h) +
                      "; expected " + std::to_string(width) + "x" + std::to_string(height));
  if (channels == 1 && subsampling != TJSAMP_GRAY)
    throw core::Error("jpeg: a colour image where a greyscale one was expected");
  if (tjDecompress2(decompressor_, jpeg.data(), (unsigned long)jpeg.size(), pixels.data(), width,
                    width * channels, height, channels == 3 ? TJPF_RGB : TJPF_GRAY,
                    TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS) != 0)
    throw core::Error(std::string("jpeg: cannot decode: ") + tjGetErrorStr2(decompressor_));
}

void JpegCoder::encode(std::span<const std::uint8_t> rgb, int width, int height, int quality,
                       std::vector<std::uint8_t>& out) {
  compress(rgb, 3, width, height, quality, out);
}

void JpegCoder::decode(std::span<const std::uint8_t> jpeg, int width, int height,
                       std::span<std::uint8_t> rgb) {
  decompress(jpeg, 3, width, height, rgb);
}

void JpegCoder::encode_gray(std::span<const std::uint8_t> grey, int width, int height, int quality,
                            std::vector<std::uint8_t>& out) {
  compress(grey, 1, width, height, quality, out);
}

void JpegCoder::decode_gray(std::span<const std::uint8_t> jpeg, int width, int height,
                            std::span<std::uint8_t> grey) {
  decompress(jpeg, 1, width, height, grey);
}

}  // namespace ti::codec
