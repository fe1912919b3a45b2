#include "rgbd_rlez.h"

#include <zlib.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <string>

#include "core/error.h"

namespace ti::codec {

namespace {

constexpr std::uint8_t kMagic[4] = {'T', 'I', 'R', 'Z'};
// The most bytes one compressed byte can inflate to (deflate's limit is 1032:1).
constexpr std::uint64_t kMaxInflateRatio = 1032;
// A depth residual (|r| <= 65535, zigzag <= 131071) takes at most 3 varint bytes.
constexpr int kMaxResidualBytes = 3;

[[noreturn]] void fail(const std::string& what) {
  throw core::Error("rgbd-rlez: " + what);
}

std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

void put_u16(std::uint8_t* p, std::uint32_t v) {
  p[0] = std::uint8_t(v);
  p[1] = std::uint8_t(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    p[i] = std::uint8_t(v >> (8 * i));
}
std::uint32_t get_u16(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8;
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

// LEB128: 7 bits per byte, least significant first, bit 7 set on all but the last byte.
void put_varint(std::vector<std::uint8_t>& out, std::uint32_t v) {
  while (v >= 0x80) {
    out.push_back(std::uint8_t(v | 0x80));
    v >>= 7;
  }
  out.push_back(std::uint8_t(v));
}
std::uint8_t* put_varint(std::uint8_t* out, std::uint32_t v) {
  while (v >= 0x80) {
    *out++ = std::uint8_t(v | 0x80);
    v >>= 7;
  }
  *out++ = std::uint8_t(v);
  return out;
}
// Reads a canonical varint of at most `max_bytes` bytes (<= 5, value < 2^32) from [p, end).
// False when it is truncated, too long, overlong (a final 0 byte after the first) or overflows.
bool get_varint(const std::uint8_t*& p, const std::uint8_t* end, int max_bytes, std::uint32_t& v) {
  std::uint64_t value = 0;
  for (int i = 0; i < max_bytes && p < end; ++i) {
    const std::uint8_t b = *p++;
    value |= std::uint64_t(b & 0x7F) << (7 * i);
    if (!(b & 0x80)) {
      if (i > 0 && b == 0)
        return false;
      if (value > 0xFFFFFFFFu)
        return false;
      v = std::uint32_t(value);
      return true;
    }
  }
  return false;
}

// LOCO-I's median edge detector from the left (a), upper (b) and upper-left (c) values.
inline int med(int a, int b, int c) {
  const int lo = std::min(a, b), hi = std::max(a, b);
  if (c >= hi)
    return lo;
  if (c <= lo)
    return hi;
  return a + b - c;
}

// Predicted colour of pixel x of row `c` below row `up` (nullptr for the first row), for one
// class of pixels: `same(row, i)` says whether pixel i of the current (row 0) or upper (row 1)
// row is of that class.
struct ColourPredictor {
  std::uint8_t last[3] = {0, 0, 0};  // the previous pixel of the class in raster order

  template <class Same>
  void predict(const std::uint8_t* c, const std::uint8_t* up, int x, Same same,
               std::uint8_t* p) const {
    if (up && same(1, x)) {
      if (x > 0 && same(0, x - 1) && same(1, x - 1)) {
        for (int k = 0; k < 3; ++k)
          p[k] = std::uint8_t(med(c[3 * (x - 1) + k], up[3 * x + k], up[3 * (x - 1) + k]));
      } else {
        std::memcpy(p, up + 3 * x, 3);
      }
    } else {
      std::memcpy(p, last, 3);
    }
  }
};

// The predicted depth of pixel x (a pixel with depth) of row `d` below row `up` (nullptr for the
// first row); `last` is the previous depth pixel's value in raster order.
inline int predict_depth(const std::uint16_t* d, const std::uint16_t* up, int x, int last) {
  if (up && up[x]) {
    if (x > 0 && d[x - 1] && up[x - 1])
      return med(d[x - 1], up[x], up[x - 1]);
    return up[x];
  }
  return last;
}

struct BodyLimits {
  std::uint64_t min = 0, max = 0;
};

BodyLimits body_limits(std::uint64_t pixels, std::uint64_t depth, bool background) {
  const std::uint64_t colour = 3 * depth + (background ? 3 * (pixels - depth) : 0);
  // Runs: at least one varint; at most pixels + 1 bytes (a run of v >= 1 pixels takes at most
  // v bytes, the first run may be an empty one) and at most 5 bytes for each of the 2 depth + 1
  // runs there can be.
  const std::uint64_t runs_max = std::min(pixels + 1, 5 * (2 * depth + 1));
  return {1 + depth + colour, runs_max + kMaxResidualBytes * depth + colour};
}

}  // namespace

RgbdRlezHeader parse_rgbd_rlez_header(std::span<const std::uint8_t> payload) {
  if (payload.size() < kRgbdRlezHeaderSize)
    fail("truncated: " + std::to_string(payload.size()) + " bytes, the header alone has " +
         std::to_string(kRgbdRlezHeaderSize));
  const std::uint8_t* p = payload.data();
  if (std::memcmp(p, kMagic, 4) != 0)
    fail("not an rgbd-rlez payload (the first bytes are not 'TIRZ')");
  if (p[4] != kRgbdRlezVersion)
    fail("version " + std::to_string(p[4]) + "; this reader knows version " +
         std::to_string(kRgbdRlezVersion));
  RgbdRlezHeader h;
  h.flags = p[5];
  if (h.flags & ~kRgbdRlezFlagBackgroundColour)
    fail("unknown flag bits " + std::to_string(h.flags & ~kRgbdRlezFlagBackgroundColour));
  if (get_u16(p + 6) != 0)
    fail("reserved bytes 6-7 are not 0");
  h.width = int(get_u16(p + 8));
  h.height = int(get_u16(p + 10));
  h.depth_pixels = get_u32(p + 12);
  h.body_size = get_u32(p + 16);
  if (h.width == 0 || h.height == 0)
    fail("the header gives an empty frame (" + size_text(h.width, h.height) + ")");
  const std::uint64_t pixels = std::uint64_t(h.width) * std::uint64_t(h.height);
  if (h.depth_pixels > pixels)
    fail("the header gives " + std::to_string(h.depth_pixels) + " depth pixels, more than the " +
         std::to_string(pixels) + " pixels of " + size_text(h.width, h.height));
  const BodyLimits limits = body_limits(pixels, h.depth_pixels, h.has_background_colour());
  if (h.body_size < limits.min || h.body_size > limits.max)
    fail("the header gives a body of " + std::to_string(h.body_size) + " bytes; a " +
         size_text(h.width, h.height) + " frame with " + std::to_string(h.depth_pixels) +
         " depth pixels has " + std::to_string(limits.min) + " to " + std::to_string(limits.max));
  const std::uint64_t compressed = payload.size() - kRgbdRlezHeaderSize;
  if (std::uint64_t(h.body_size) > kMaxInflateRatio * compressed)
    fail("the header gives a body of " + std::to_string(h.body_size) + " bytes, more than " +
         std::to_string(compressed) + " compressed bytes can hold");
  if (compressed > UINT_MAX)
    fail("payload of " + std::to_string(payload.size()) + " bytes is too large");
  return h;
}

// ---------------------------------------------------------------------------------------------
// Encoder

struct RgbdRlezEncoder::Zlib {
  z_stream s{};
  bool ready = false;
  ~Zlib() {
    if (ready)
      deflateEnd(&s);
  }
};

RgbdRlezEncoder::RgbdRlezEncoder(const RgbdRlezOptions& options) : zlib_(std::make_unique<Zlib>()) {
  set_options(options);
}

RgbdRlezEncoder::~RgbdRlezEncoder() = default;

void RgbdRlezEncoder::set_options(const RgbdRlezOptions& options) {
  if (options.level < 0 || options.level > 9)
    throw core::Error("rgbd-rlez: zlib level " + std::to_string(options.level) + " is not in 0..9");
  if (zlib_->ready) {
    deflateEnd(&zlib_->s);
    zlib_->ready = false;
  }
  zlib_->s = z_stream{};
  const int strategy = options.strategy == RlezStrategy::kRle ? Z_RLE : Z_DEFAULT_STRATEGY;
  if (deflateInit2(&zlib_->s, options.level, Z_DEFLATED, 15, 8, strategy) != Z_OK)
    throw core::Error("rgbd-rlez: cannot initialise zlib");
  zlib_->ready = true;
  options_ = options;
}

// Long as one piece: the format's two passes and its zlib sections, in the order they are written.
void RgbdRlezEncoder::encode(const core::RgbdFrame& frame, std::vector<std::uint8_t>& out) {
  frame.validate();
  const int w = frame.width(), h = frame.height();
  if (w < 1 || h < 1 || w > 65535 || h > 65535)
    fail("cannot code a " + size_text(w, h) + " frame (width and height must be 1..65535)");
  const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);

  // Pass 1: the runs, the depth pixel count, and whether any no-depth pixel has colour.
  runs_.clear();
  std::uint32_t run = 0, depth_pixels = 0;
  bool in_depth = false, background = false;
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* d = frame.depth_mm.ptr<std::uint16_t>(y);
    const std::uint8_t* c = frame.colour.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const bool v = d[x] != 0;
      if (v != in_depth) {
        put_varint(runs_, run);
        run = 0;
        in_depth = v;
      }
      ++run;
      depth_pixels += v;
      background |= !v && (c[3 * x] | c[3 * x + 1] | c[3 * x + 2]);
    }
  }
  put_varint(runs_, run);

  // Pass 2: depth residuals and colour residuals of both classes.
  const std::size_t background_pixels = background ? std::size_t(pixels - depth_pixels) : 0;
  if (depth_.size() < std::size_t(kMaxResidualBytes) * depth_pixels)
    depth_.resize(std::size_t(kMaxResidualBytes) * depth_pixels);
  if (colour_.size() < 3 * std::size_t(depth_pixels))
    colour_.resize(3 * std::size_t(depth_pixels));
  if (background_.size() < 3 * background_pixels)
    background_.resize(3 * background_pixels);
  std::uint8_t* dp = depth_.data();
  std::uint8_t* cp = colour_.data();
  std::uint8_t* bp = background_.data();
  int last_depth = 0;
  ColourPredictor fg, bg;
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* d = frame.depth_mm.ptr<std::uint16_t>(y);
    const std::uint16_t* du = y > 0 ? frame.depth_mm.ptr<std::uint16_t>(y - 1) : nullptr;
    const std::uint8_t* c = frame.colour.ptr<std::uint8_t>(y);
    const std::uint8_t* cu = y > 0 ? frame.colour.ptr<std::uint8_t>(y - 1) : nullptr;
    // The class tests of the colour predictors: pixel i of this row (0) or the upper row (1).
    const auto has_depth = [&](int row, int i) { return (row ? du : d)[i] != 0; };
    const auto no_depth = [&](int row, int i) { return (row ? du : d)[i] == 0; };
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* px = c + 3 * x;
      std::uint8_t pred[3];
      std::uint8_t* q;
      ColourPredictor* cls;
      if (d[x]) {
        const int r = int(d[x]) - predict_depth(d, du, x, last_depth);
        dp = put_varint(dp, (std::uint32_t(r) << 1) ^ std::uint32_t(r >> 31));
        last_depth = d[x];
        fg.predict(c, cu, x, has_depth, pred);
        q = cp;
        cp += 3;
        cls = &fg;
      } else if (background) {
        bg.predict(c, cu, x, no_depth, pred);
        q = bp;
        bp += 3;
        cls = &bg;
      } else {
        continue;
      }
      const std::uint8_t g = std::uint8_t(px[1] - pred[1]);
      q[0] = std::uint8_t(px[0] - pred[0] - g);
      q[1] = g;
      q[2] = std::uint8_t(px[2] - pred[2] - g);
      std::memcpy(cls->last, px, 3);
    }
  }
  const std::size_t depth_bytes = std::size_t(dp - depth_.data());
  const std::uint64_t body = runs_.size() + depth_bytes + 3 * std::uint64_t(depth_pixels) +
                             3 * std::uint64_t(background_pixels);
  if (body > 0xFFFFFFFFu)
    fail("a " + size_text(w, h) + " frame's body of " + std::to_string(body) +
         " bytes is more than the format's 4 GiB");

  // zlib over the four sections, straight after the header.
  z_stream& s = zlib_->s;
  if (deflateReset(&s) != Z_OK)
    fail("cannot reset zlib");
  out.resize(kRgbdRlezHeaderSize + deflateBound(&s, uLong(body)));
  s.next_out = out.data() + kRgbdRlezHeaderSize;
  s.avail_out = uInt(std::min<std::size_t>(out.size() - kRgbdRlezHeaderSize, UINT_MAX));
  auto pump = [&](const std::uint8_t* data, std::size_t n, int flush) {
    s.next_in = const_cast<Bytef*>(data);
    s.avail_in = uInt(n);
    for (;;) {
      if (s.avail_out == 0) {
        const std::size_t used = std::size_t(s.next_out - out.data());
        out.resize(2 * out.size());
        s.next_out = out.data() + used;
        s.avail_out = uInt(std::min<std::size_t>(out.size() - used, UINT_MAX));
      }
      const int rc = deflate(&s, flush);
      if (rc == Z_STREAM_ERROR)
        fail("zlib failed");
      if (flush == Z_FINISH ? rc == Z_STREAM_END : s.avail_in == 0)
        return;
    }
  };
  pump(runs_.data(), runs_.size(), Z_NO_FLUSH);
  pump(depth_.data(), depth_bytes, Z_NO_FLUSH);
  pump(colour_.data(), 3 * std::size_t(depth_pixels), Z_NO_FLUSH);
  pump(background_.data(), 3 * background_pixels, Z_FINISH);
  out.resize(std::size_t(s.next_out - out.data()));

  std::uint8_t* p = out.data();
  std::memcpy(p, kMagic, 4);
  p[4] = kRgbdRlezVersion;
  p[5] = background ? kRgbdRlezFlagBackgroundColour : 0;
  put_u16(p + 6, 0);
  put_u16(p + 8, std::uint32_t(w));
  put_u16(p + 10, std::uint32_t(h));
  put_u32(p + 12, depth_pixels);
  put_u32(p + 16, std::uint32_t(body));
}

// ---------------------------------------------------------------------------------------------
// Decoder

struct RgbdRlezDecoder::Zlib {
  z_stream s{};
  bool ready = false;
  ~Zlib() {
    if (ready)
      inflateEnd(&s);
  }
};

RgbdRlezDecoder::RgbdRlezDecoder() : zlib_(std::make_unique<Zlib>()) {
  if (inflateInit(&zlib_->s) != Z_OK)
    throw core::Error("rgbd-rlez: cannot initialise zlib");
  zlib_->ready = true;
}

RgbdRlezDecoder::~RgbdRlezDecoder() = default;

// Long as one piece: the payload's sections in their order, each checked before the next.
void RgbdRlezDecoder::decode(std::span<const std::uint8_t> payload, int width, int height,
                             core::RgbdFrame& out) {
  const RgbdRlezHeader hd = parse_rgbd_rlez_header(payload);
  if (hd.width != width || hd.height != height)
    fail("the payload holds a " + size_text(hd.width, hd.height) + " frame, the stream is " +
         size_text(width, height));
  const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
  const std::uint32_t n_depth = hd.depth_pixels;

  // Inflate exactly body_size bytes (the header check bounds it).
  if (body_.size() < hd.body_size)
    body_.resize(hd.body_size);
  z_stream& s = zlib_->s;
  if (inflateReset(&s) != Z_OK)
    fail("cannot reset zlib");
  s.next_in = const_cast<Bytef*>(payload.data() + kRgbdRlezHeaderSize);
  s.avail_in = uInt(payload.size() - kRgbdRlezHeaderSize);
  s.next_out = body_.data();
  s.avail_out = hd.body_size;
  const int rc = inflate(&s, Z_FINISH);
  const auto inflated = [&] { return std::to_string(hd.body_size - s.avail_out); };
  if (rc == Z_STREAM_END) {
    if (s.avail_out != 0)
      fail("the body inflates to " + inflated() + " bytes, the header says " +
           std::to_string(hd.body_size));
    if (s.avail_in != 0)
      fail(std::to_string(s.avail_in) + " bytes after the end of the zlib stream");
  } else if (rc == Z_BUF_ERROR && s.avail_out == 0) {
    fail("the body inflates to more than the " + std::to_string(hd.body_size) +
         " bytes the header says");
  } else if (rc == Z_BUF_ERROR) {
    fail("truncated: the zlib stream ends after " + inflated() + " of " +
         std::to_string(hd.body_size) + " body bytes");
  } else if (rc == Z_DATA_ERROR) {
    fail(std::string("corrupt zlib stream (") + (s.msg ? s.msg : "data error") + ") after " +
         inflated() + " body bytes");
  } else {
    fail("zlib error " + std::to_string(rc));
  }

  // Runs: checked here, read again while the pixels are rebuilt.
  const std::uint8_t* p = body_.data();
  const std::uint8_t* const end = body_.data() + hd.body_size;
  std::uint64_t covered = 0, depth_covered = 0;
  for (std::size_t k = 0; covered < pixels; ++k) {
    std::uint32_t v = 0;
    if (!get_varint(p, end, 5, v))
      fail("run " + std::to_string(k) + " is not a valid varint (or the body ends in the runs)");
    if (v == 0 && k > 0)
      fail("run " + std::to_string(k) + " is empty (only the first run may be)");
    if (v > pixels - covered)
      fail("run " + std::to_string(k) + " of " + std::to_string(v) + " pixels goes past the " +
           std::to_string(pixels) + " pixels of the frame");
    covered += v;
    if (k % 2 == 1)
      depth_covered += v;
  }
  const std::uint8_t* const runs_end = p;
  if (depth_covered != n_depth)
    fail("the runs give " + std::to_string(depth_covered) + " depth pixels, the header says " +
         std::to_string(n_depth));

  // The depth residuals: n_depth varints; then the colour sections, which must end the body.
  const std::uint8_t* const depth_begin = p;
  for (std::uint32_t n = 0; n < n_depth; ++p) {
    if (p == end)
      fail("the body ends in the depth residuals");
    n += !(*p & 0x80);
  }
  const std::uint8_t* const depth_end = p;
  const std::uint64_t colour_bytes =
      3 * std::uint64_t(n_depth) + (hd.has_background_colour() ? 3 * (pixels - n_depth) : 0);
  if (std::uint64_t(end - depth_end) != colour_bytes)
    fail("after runs and depth residuals the body has " + std::to_string(end - depth_end) +
         " bytes of colour; " + std::to_string(colour_bytes) + " expected");
  const std::uint8_t* cp = depth_end;
  const std::uint8_t* bp = depth_end + 3 * std::size_t(n_depth);
  const bool background = hd.has_background_colour();

  out.depth_mm.create(height, width, CV_16UC1);
  out.colour.create(height, width, CV_8UC3);
  const std::uint8_t* dp = depth_begin;
  int last_depth = 0;
  ColourPredictor fg, bg;
  const std::uint8_t* rp = body_.data();
  bool depth_run = false;
  std::uint32_t remaining = 0;
  if (!get_varint(rp, runs_end, 5, remaining))
    fail("the runs end before the frame");
  for (int y = 0; y < height; ++y) {
    std::uint16_t* d = out.depth_mm.ptr<std::uint16_t>(y);
    const std::uint16_t* du = y > 0 ? out.depth_mm.ptr<std::uint16_t>(y - 1) : nullptr;
    std::uint8_t* c = out.colour.ptr<std::uint8_t>(y);
    const std::uint8_t* cu = y > 0 ? out.colour.ptr<std::uint8_t>(y - 1) : nullptr;
    const auto has_depth = [&](int row, int i) { return (row ? du : d)[i] != 0; };
    const auto no_depth = [&](int row, int i) { return (row ? du : d)[i] == 0; };
    for (int x = 0; x < width; ++x) {
      while (remaining == 0) {  // runs cover the frame exactly; only run 0 may be empty
        if (!get_varint(rp, runs_end, 5, remaining))
          fail("the runs end before the frame");  // checked above: cannot happen
        depth_run = !depth_run;
      }
      --remaining;
      std::uint8_t* px = c + 3 * x;
      std::uint8_t pred[3];
      const std::uint8_t* q;
      ColourPredictor* cls;
      if (depth_run) {
        std::uint32_t zz = 0;
        if (!get_varint(dp, depth_end, kMaxResidualBytes, zz))
          fail("the depth residual of pixel (" + std::to_string(x) + ", " + std::to_string(y) +
               ") is not a valid varint of at most 3 bytes");
        const int r = int(zz >> 1) ^ -int(zz & 1);
        const int v = predict_depth(d, du, x, last_depth) + r;
        if (v < 1 || v > 65535)
          fail("the depth of pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") is " +
               std::to_string(v) + ", outside 1..65535");
        d[x] = std::uint16_t(v);
        last_depth = v;
        fg.predict(c, cu, x, has_depth, pred);
        q = cp;
        cp += 3;
        cls = &fg;
      } else {
        d[x] = 0;
        if (!background) {
          px[0] = px[1] = px[2] = 0;
          continue;
        }
        bg.predict(c, cu, x, no_depth, pred);
        q = bp;
        bp += 3;
        cls = &bg;
      }
      px[1] = std::uint8_t(pred[1] + q[1]);
      px[0] = std::uint8_t(pred[0] + q[0] + q[1]);
      px[2] = std::uint8_t(pred[2] + q[2] + q[1]);
      std::memcpy(cls->last, px, 3);
    }
  }
}

std::vector<std::uint8_t> encode_rgbd_rlez(const core::RgbdFrame& frame,
                                           const RgbdRlezOptions& options) {
  std::vector<std::uint8_t> out;
  RgbdRlezEncoder(options).encode(frame, out);
  return out;
}

core::RgbdFrame decode_rgbd_rlez(std::span<const std::uint8_t> payload, int width, int height) {
  core::RgbdFrame frame;
  RgbdRlezDecoder().decode(payload, width, height, frame);
  return frame;
}

}  // namespace ti::codec
