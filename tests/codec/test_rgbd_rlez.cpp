// lib/codec rgbd_rlez: bit-exact round trips (studio ground truth, titrinocular output, edge
// cases, noise), the header, and payloads that are truncated, corrupt or lie.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "core/error.h"
#include "stereo/trinocular.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"

using ti::codec::decode_rgbd_rlez;
using ti::codec::encode_rgbd_rlez;
using ti::codec::parse_rgbd_rlez_header;
using ti::codec::RgbdRlezDecoder;
using ti::codec::RgbdRlezEncoder;
using ti::codec::RgbdRlezHeader;
using ti::codec::RgbdRlezOptions;
using ti::codec::RlezStrategy;
using ti::core::RgbdFrame;
using Bytes = std::vector<std::uint8_t>;

namespace {

bool same(const RgbdFrame& a, const RgbdFrame& b) {
  return a.depth_mm.size() == b.depth_mm.size() && a.colour.size() == b.colour.size() &&
         a.depth_mm.type() == b.depth_mm.type() && a.colour.type() == b.colour.type() &&
         cv::norm(a.depth_mm, b.depth_mm, cv::NORM_INF) == 0 &&
         cv::norm(a.colour, b.colour, cv::NORM_INF) == 0;
}

// Encodes, checks the header, decodes, and expects the same frame; returns the payload.
Bytes round_trip(const RgbdFrame& f, const RgbdRlezOptions& options = {}) {
  const Bytes payload = encode_rgbd_rlez(f, options);
  const RgbdRlezHeader h = parse_rgbd_rlez_header(payload);
  EXPECT_EQ(h.width, f.width());
  EXPECT_EQ(h.height, f.height());
  EXPECT_EQ(h.depth_pixels, std::uint32_t(f.valid_pixels()));
  const RgbdFrame back = decode_rgbd_rlez(payload, f.width(), f.height());
  EXPECT_TRUE(same(f, back)) << f.width() << "x" << f.height();
  return payload;
}

double ratio(const RgbdFrame& f, const Bytes& payload) {
  return 5.0 * f.width() * f.height() / double(payload.size());
}

RgbdFrame frame_of(const cv::Mat& depth_mm, const cv::Mat& colour) {
  RgbdFrame f;
  f.depth_mm = depth_mm;
  f.colour = colour;
  return f;
}

// Black where there is no depth, as titrinocular writes.
RgbdFrame without_background(const RgbdFrame& f) {
  RgbdFrame g = frame_of(f.depth_mm.clone(), f.colour.clone());
  g.colour.setTo(cv::Scalar::all(0), f.depth_mm == 0);
  return g;
}

RgbdFrame random_frame(int w, int h, std::uint32_t seed, double depth_fraction,
                       bool background = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  RgbdFrame f(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool valid = u(rng) < depth_fraction;
      f.depth_mm.at<std::uint16_t>(y, x) = valid ? std::uint16_t(1 + rng() % 65535) : 0;
      if (valid || background)
        f.colour.at<cv::Vec3b>(y, x) = cv::Vec3b(rng() & 255, rng() & 255, rng() & 255);
    }
  return f;
}

const std::vector<RgbdFrame>& studio_truth() {
  static const std::vector<RgbdFrame> frames = [] {
    std::vector<RgbdFrame> v;
    const ti::core::Rig rig = ti::studio::make_studio_rig();
    for (int cluster : {0, 3, 7, 10}) {
      ti::studio::StudioSettings settings;
      settings.cluster = cluster;
      ti::studio::Studio studio(settings, rig);
      for (double t : {1.0, 4.5})
        v.push_back(studio.render(t, 0, ti::studio::StudioOutput::kRgbd).truth);
    }
    return v;
  }();
  return frames;
}

// A raw zlib stream of `body`, for hand-made payloads.
Bytes deflate_bytes(const Bytes& body) {
  uLongf n = compressBound(uLong(body.size()));
  Bytes out(n);
  EXPECT_EQ(compress2(out.data(), &n, body.data(), uLong(body.size()), 6), Z_OK);
  out.resize(n);
  return out;
}

Bytes header(int w, int h, std::uint8_t flags, std::uint32_t depth, std::uint32_t body) {
  Bytes b = {'T', 'I', 'R', 'Z', 1, flags, 0, 0};
  for (std::uint32_t v : {std::uint32_t(w), std::uint32_t(h)})
    b.insert(b.end(), {std::uint8_t(v), std::uint8_t(v >> 8)});
  for (std::uint32_t v : {depth, body})
    b.insert(b.end(),
             {std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16), std::uint8_t(v >> 24)});
  return b;
}

// A payload made of a header for `body` (its true size unless `body_size` is given) and the
// body deflated.
Bytes payload_of(int w, int h, std::uint8_t flags, std::uint32_t depth, const Bytes& body,
                 std::uint32_t body_size = 0) {
  Bytes p = header(w, h, flags, depth, body_size ? body_size : std::uint32_t(body.size()));
  const Bytes z = deflate_bytes(body);
  p.insert(p.end(), z.begin(), z.end());
  return p;
}

std::string decode_error(const Bytes& payload, int w, int h) {
  try {
    decode_rgbd_rlez(payload, w, h);
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "(decoded)";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST(RgbdRlez, StudioGroundTruthRoundTripsBitExact) {
  double total_ratio = 0;
  for (const RgbdFrame& f : studio_truth()) {
    ASSERT_GT(f.valid_pixels(), 3000);
    const Bytes payload = round_trip(f);
    // The room's colour is there where there is no depth: it must be sent.
    EXPECT_TRUE(parse_rgbd_rlez_header(payload).has_background_colour());
    total_ratio += ratio(f, payload);
  }
  const double mean = total_ratio / double(studio_truth().size());
  std::printf("studio ground truth: mean ratio %.2f\n", mean);
  EXPECT_GT(mean, 3.0);
}

TEST(RgbdRlez, BlackBackgroundIsNotSentAndCompressesMuchBetter) {
  for (const RgbdFrame& truth : studio_truth()) {
    const RgbdFrame f = without_background(truth);
    const Bytes payload = round_trip(f);
    EXPECT_FALSE(parse_rgbd_rlez_header(payload).has_background_colour());
    EXPECT_GT(ratio(f, payload), 12.0);
    EXPECT_LT(payload.size(), encode_rgbd_rlez(truth).size() / 3);
  }
}

// What the cluster link really carries: titrinocular's depth and colour of a studio cluster.
// The original system reported 10-14:1.
TEST(RgbdRlez, TrinocularOutputRoundTripsAtTheOriginalSystemsRatio) {
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  ti::studio::StudioSettings settings;
  settings.cluster = 1;
  ti::studio::Studio studio(settings, rig);
  ti::stereo::TrinocularDepth depth(rig.clusters[1]);
  RgbdFrame out;
  std::uint64_t key = 1;
  for (int i = 0; i < 10; ++i) {
    const auto im = studio.render_empty(i / 15.0, key++).images;
    depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
  }
  RgbdRlezEncoder encoder;
  RgbdRlezDecoder decoder;
  Bytes payload;
  RgbdFrame back;
  for (double t : {1.0, 3.0, 5.0}) {
    const auto im = studio.render(t, key++, ti::studio::StudioOutput::kCluster).images;
    depth.process({im.gray[0], im.gray[1], im.gray[2]}, im.colour, out);
    ASSERT_GT(out.valid_pixels(), 3000);
    encoder.encode(out, payload);
    decoder.decode(payload, out.width(), out.height(), back);
    EXPECT_TRUE(same(out, back)) << "t = " << t;
    EXPECT_FALSE(parse_rgbd_rlez_header(payload).has_background_colour());
    std::printf("titrinocular, cluster 1, t = %.0f s: %d depth pixels, %zu bytes, ratio %.1f\n", t,
                out.valid_pixels(), payload.size(), ratio(out, payload));
    EXPECT_GT(ratio(out, payload), 9.0);  // cluster 1 is a narrow one: many depth pixels
  }
}

TEST(RgbdRlez, EmptyAndFullFrames) {
  // No depth, black: a few bytes.
  const RgbdFrame empty(320, 240);
  const Bytes p = round_trip(empty);
  EXPECT_LT(p.size(), 40u);
  EXPECT_FALSE(parse_rgbd_rlez_header(p).has_background_colour());
  // No depth but a colour everywhere.
  RgbdFrame grey(320, 240);
  grey.colour.setTo(cv::Scalar(90, 91, 92));
  EXPECT_TRUE(parse_rgbd_rlez_header(round_trip(grey)).has_background_colour());
  // One pixel of background colour among black.
  RgbdFrame speck(16, 12);
  speck.colour.at<cv::Vec3b>(11, 15) = cv::Vec3b(0, 0, 1);
  EXPECT_TRUE(parse_rgbd_rlez_header(round_trip(speck)).has_background_colour());
  // Depth everywhere: a plane, the extremes, and jumps between them.
  RgbdFrame full(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      full.depth_mm.at<std::uint16_t>(y, x) = std::uint16_t(1000 + 3 * x + 7 * y);
      full.colour.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 4, y * 5, 255 - x);
    }
  round_trip(full);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      full.depth_mm.at<std::uint16_t>(y, x) = (x + y) % 2 ? 65535 : 1;
  round_trip(full);
}

TEST(RgbdRlez, TinyAndOddSizes) {
  for (std::uint16_t d : {0, 1, 2, 1000, 65534, 65535})
    for (const cv::Vec3b& c : {cv::Vec3b(0, 0, 0), cv::Vec3b(255, 0, 128), cv::Vec3b(1, 1, 1)}) {
      RgbdFrame f(1, 1);
      f.depth_mm.at<std::uint16_t>(0, 0) = d;
      f.colour.at<cv::Vec3b>(0, 0) = c;
      round_trip(f);
    }
  std::uint32_t seed = 1;
  for (auto [w, h] : {std::pair{1, 2}, std::pair{2, 1}, std::pair{1, 100}, std::pair{100, 1},
                      std::pair{3, 3}, std::pair{7, 5}, std::pair{321, 239}, std::pair{33, 1}})
    for (double fraction : {0.0, 0.3, 0.9, 1.0}) {
      round_trip(random_frame(w, h, seed++, fraction));
      round_trip(random_frame(w, h, seed++, fraction, false));
    }
}

TEST(RgbdRlez, RandomNoiseRoundTripsAtEveryOption) {
  const RgbdFrame noise = random_frame(160, 120, 42, 0.5);
  const Bytes rle = round_trip(noise);
  // Noise does not compress; the payload stays near the raw size.
  EXPECT_LT(ratio(noise, rle), 1.2);
  EXPECT_GT(ratio(noise, rle), 0.8);
  for (int level = 0; level <= 9; ++level)
    for (RlezStrategy strategy : {RlezStrategy::kRle, RlezStrategy::kLz77}) {
      round_trip(noise, {.level = level, .strategy = strategy});
      round_trip(studio_truth()[0], {.level = level, .strategy = strategy});
    }
  EXPECT_THROW(RgbdRlezEncoder({.level = 10}), ti::core::Error);
  EXPECT_THROW(RgbdRlezEncoder({.level = -1}), ti::core::Error);
}

// One encoder and one decoder for frames of changing sizes, inputs with strides, and the same
// bytes for the same frame.
TEST(RgbdRlez, ReusedCodersStridesAndDeterminism) {
  RgbdRlezEncoder encoder;
  RgbdRlezDecoder decoder;
  Bytes payload;
  RgbdFrame back;
  for (const RgbdFrame& f :
       {studio_truth()[1], random_frame(7, 5, 3, 0.5), RgbdFrame(1, 1), studio_truth()[2]}) {
    encoder.encode(f, payload);
    EXPECT_EQ(payload, encode_rgbd_rlez(f));
    decoder.decode(payload, f.width(), f.height(), back);
    EXPECT_TRUE(same(f, back));
  }
  // A region of interest (rows with a stride) codes as its continuous copy, and decodes into a
  // region of another image without touching the pixels around it.
  const RgbdFrame& big = studio_truth()[3];
  const cv::Rect roi(40, 30, 201, 151);
  const RgbdFrame part = frame_of(big.depth_mm(roi), big.colour(roi));
  const RgbdFrame copy = frame_of(part.depth_mm.clone(), part.colour.clone());
  ASSERT_FALSE(part.depth_mm.isContinuous());
  encoder.encode(part, payload);
  EXPECT_EQ(payload, encode_rgbd_rlez(copy));
  cv::Mat depth_canvas(200, 300, CV_16UC1, cv::Scalar(7)),
      colour_canvas(200, 300, CV_8UC3, cv::Scalar(1, 2, 3));
  RgbdFrame into =
      frame_of(depth_canvas(cv::Rect(10, 20, 201, 151)), colour_canvas(cv::Rect(10, 20, 201, 151)));
  decoder.decode(payload, 201, 151, into);
  EXPECT_EQ(into.depth_mm.data, depth_canvas.ptr(20) + 2 * 10);  // written in place
  EXPECT_TRUE(same(into, copy));
  EXPECT_EQ(cv::countNonZero(depth_canvas != 7), cv::countNonZero(copy.depth_mm != 7));
  EXPECT_EQ(depth_canvas.at<std::uint16_t>(19, 10), 7);
  EXPECT_EQ(colour_canvas.at<cv::Vec3b>(171, 211), cv::Vec3b(1, 2, 3));
}

TEST(RgbdRlez, InvalidFramesAreRefused) {
  RgbdFrame f(4, 3);
  f.colour = cv::Mat(3, 5, CV_8UC3);
  EXPECT_THROW(encode_rgbd_rlez(f), ti::core::Error);
  f.colour = cv::Mat(3, 4, CV_8UC4);
  EXPECT_THROW(encode_rgbd_rlez(f), ti::core::Error);
  EXPECT_THROW(encode_rgbd_rlez(RgbdFrame()), ti::core::Error);
}

TEST(RgbdRlez, HeaderErrorsNameTheProblem) {
  const Bytes good = encode_rgbd_rlez(random_frame(8, 6, 5, 0.5));
  EXPECT_EQ(decode_error(good, 8, 6), "(decoded)");
  EXPECT_EQ(decode_error(good, 6, 8),
            "rgbd-rlez: the payload holds a 8x6 frame, the stream is 6x8");
  EXPECT_EQ(decode_error(Bytes(good.begin(), good.begin() + 7), 8, 6),
            "rgbd-rlez: truncated: 7 bytes, the header alone has 20");
  Bytes b = good;
  b[0] = 'X';
  EXPECT_EQ(decode_error(b, 8, 6),
            "rgbd-rlez: not an rgbd-rlez payload (the first bytes are not "
            "'TIRZ')");
  b = good;
  b[4] = 2;
  EXPECT_EQ(decode_error(b, 8, 6), "rgbd-rlez: version 2; this reader knows version 1");
  b = good;
  b[5] |= 4;
  EXPECT_EQ(decode_error(b, 8, 6), "rgbd-rlez: unknown flag bits 4");
  b = good;
  b[7] = 1;
  EXPECT_EQ(decode_error(b, 8, 6), "rgbd-rlez: reserved bytes 6-7 are not 0");
  EXPECT_TRUE(contains(decode_error(header(0, 6, 0, 0, 1), 0, 6), "empty frame"));
  EXPECT_EQ(decode_error(header(8, 6, 0, 49, 200), 8, 6),
            "rgbd-rlez: the header gives 49 depth pixels, more than the 48 pixels of 8x6");
  // A body size the frame cannot have (48 pixels, no depth, no colour: 1 to 5 bytes).
  EXPECT_EQ(decode_error(payload_of(8, 6, 0, 0, {48}, 6), 8, 6),
            "rgbd-rlez: the header gives a body of 6 bytes; a 8x6 frame with 0 depth pixels has "
            "1 to 5");
}

// A header that promises a huge body from a few compressed bytes is refused before anything is
// allocated for it; the body limits follow from the caps' frame size.
TEST(RgbdRlez, ZipBombsAndLyingSizesAreRefused) {
  // 4000x4000 with background colour: a body of up to 16M x 7 bytes would be plausible for the
  // size, but not from 30 compressed bytes.
  Bytes bomb = header(4000, 4000, 1, 0, 48000003);
  bomb.resize(bomb.size() + 30, 0);
  EXPECT_TRUE(contains(decode_error(bomb, 4000, 4000), "more than 30 compressed bytes can hold"));
  // A real stream of zeros inflating to far more than the header says.
  const Bytes zeros(1 << 20, 0);
  const Bytes long_body = payload_of(320, 240, 0, 0, zeros, 3);
  EXPECT_EQ(decode_error(long_body, 320, 240),
            "rgbd-rlez: the body inflates to more than the 3 bytes the header says");
  // Fewer bytes than the header says.
  EXPECT_EQ(decode_error(payload_of(8, 6, 0, 0, {48}, 2), 8, 6),
            "rgbd-rlez: the body inflates to 1 bytes, the header says 2");
  // Bytes after the zlib stream.
  Bytes trailing = payload_of(8, 6, 0, 0, {48});
  trailing.push_back(0);
  EXPECT_EQ(decode_error(trailing, 8, 6), "rgbd-rlez: 1 bytes after the end of the zlib stream");
}

TEST(RgbdRlez, BodyErrorsNameTheProblem) {
  // 4x2 = 8 pixels. A correct body: 3 no-depth, 2 depth (residuals 1000 -> zigzag 2000, then 0),
  // 3 no-depth; colour of the two depth pixels.
  const Bytes runs = {3, 2, 3};
  const Bytes residuals = {0xD0, 0x0F, 0};
  const Bytes colour(6, 9);
  auto body = [](std::initializer_list<Bytes> parts) {
    Bytes b;
    for (const Bytes& p : parts)
      b.insert(b.end(), p.begin(), p.end());
    return b;
  };
  const Bytes good = payload_of(4, 2, 0, 2, body({runs, residuals, colour}));
  const RgbdFrame f = decode_rgbd_rlez(good, 4, 2);
  EXPECT_EQ(f.depth_mm.at<std::uint16_t>(0, 3), 1000);
  EXPECT_EQ(f.depth_mm.at<std::uint16_t>(1, 0), 1000);
  EXPECT_EQ(f.valid_pixels(), 2);
  EXPECT_EQ(f.colour.at<cv::Vec3b>(0, 3), cv::Vec3b(18, 9, 18));  // green added to red and blue

  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({{3, 2, 4}, residuals, colour})), 4, 2),
            "rgbd-rlez: run 2 of 4 pixels goes past the 8 pixels of the frame");
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({{3, 0, 2, 3}, residuals, colour})), 4, 2),
            "rgbd-rlez: run 1 is empty (only the first run may be)");
  EXPECT_EQ(
      decode_error(payload_of(4, 2, 0, 3, body({{3, 2, 3}, residuals, colour, {9, 9, 9}})), 4, 2),
      "rgbd-rlez: the runs give 2 depth pixels, the header says 3");
  // Overlong varint (0x83 0x00 for 3), and a varint cut by the end of the body.
  EXPECT_TRUE(contains(decode_error(payload_of(4, 2, 0, 0, {0x83, 0x00}), 4, 2),
                       "run 0 is not a valid varint"));
  EXPECT_TRUE(
      contains(decode_error(payload_of(4, 2, 0, 0, {0x83}), 4, 2), "run 0 is not a valid varint"));
  // A residual that takes the depth below 1 or above 65535.
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({runs, {1, 0}, colour})), 4, 2),
            "rgbd-rlez: the depth of pixel (3, 0) is -1, outside 1..65535");
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({runs, {0x80, 0x80, 0x08, 0}, colour})), 4, 2),
            "rgbd-rlez: the depth of pixel (3, 0) is 65536, outside 1..65535");
  EXPECT_EQ(
      decode_error(payload_of(4, 2, 0, 2, body({runs, {0x80, 0x80, 0x80, 0x01, 0}, colour})), 4, 2),
      "rgbd-rlez: the depth residual of pixel (3, 0) is not a valid varint of at most 3 "
      "bytes");
  // Sections that do not add up.
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({runs, residuals, Bytes(5, 9)})), 4, 2),
            "rgbd-rlez: after runs and depth residuals the body has 5 bytes of colour; 6 expected");
  EXPECT_EQ(
      decode_error(payload_of(4, 2, 1, 2, body({runs, residuals, colour, Bytes(17, 0)})), 4, 2),
      "rgbd-rlez: after runs and depth residuals the body has 23 bytes of colour; 24 expected");
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({runs, {0x80, 0x80}, colour})), 4, 2),
            "rgbd-rlez: after runs and depth residuals the body has 4 bytes of colour; 6 "
            "expected");
  EXPECT_EQ(decode_error(payload_of(4, 2, 0, 2, body({runs, Bytes(6, 0x80)})), 4, 2),
            "rgbd-rlez: the body ends in the depth residuals");
}

// Every prefix of a payload is refused; so is almost every damaged payload, and what is not
// refused decodes to a frame of the right size. (The ASan build checks that nothing is read out
// of bounds.)
TEST(RgbdRlez, TruncatedAndCorruptPayloadsNeverCrash) {
  RgbdFrame f = random_frame(24, 18, 9, 0.6);
  f.depth_mm(cv::Rect(0, 0, 12, 18)).setTo(0);  // runs, background, smooth and noisy parts
  f.depth_mm(cv::Rect(4, 4, 8, 8)).setTo(1500);
  for (const Bytes& payload : {encode_rgbd_rlez(f), encode_rgbd_rlez(without_background(f)),
                               encode_rgbd_rlez(f, {.level = 0})}) {
    for (std::size_t n = 0; n < payload.size(); ++n) {
      const std::string e = decode_error(Bytes(payload.begin(), payload.begin() + long(n)), 24, 18);
      EXPECT_NE(e, "(decoded)") << n;
    }
    std::mt19937 rng(7);
    int decoded = 0;
    RgbdRlezDecoder decoder;
    RgbdFrame out;
    for (int trial = 0; trial < 4000; ++trial) {
      Bytes b = payload;
      const int flips = 1 + int(rng() % 3);
      for (int k = 0; k < flips; ++k)
        b[rng() % b.size()] ^= std::uint8_t(1 + rng() % 255);
      try {
        decoder.decode(b, 24, 18, out);
        ++decoded;
        EXPECT_EQ(out.width(), 24);
        EXPECT_EQ(out.height(), 18);
      } catch (const ti::core::Error&) {
      }
    }
    // zlib's checksum catches nearly everything that is not in the header.
    std::printf("%zu-byte payload: %d of 4000 damaged copies decoded\n", payload.size(), decoded);
    EXPECT_LT(decoded, 40);
  }
}
