// lib/codec skeleton codec: byte I/O, PNG and JPEG coding, link grids and the atlas, pose
// coding, encoder/decoder round trips on a synthetic two-link body (motion, residuals, levels),
// and frames that are out of order, truncated, flipped or lying.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "codec/binary_coder.h"
#include "codec/byte_io.h"
#include "codec/image_coding.h"
#include "codec/link_grid.h"
#include "codec/skel_bitstream.h"
#include "codec/skel_codec.h"
#include "common/cylinder_body.h"
#include "core/error.h"

using namespace ti::codec;
using ti::core::Error;
using Bytes = std::vector<std::uint8_t>;
using ti::test::CylinderBody;
using ti::test::moved_pose;

namespace {

TEST(ByteIo, RoundTripsEveryField) {
  Bytes b;
  ByteWriter w(b);
  w.u8(0xab);
  w.u16(0xbeef);
  w.u32(0xdeadbeef);
  w.i32(-123456789);
  w.f32(-1.5f);
  for (const std::uint32_t v : {0u, 127u, 128u, 16383u, 16384u, 0xffffffffu})
    w.varint(v);
  for (const std::int32_t v : {0, -1, 1, -64, 64, INT32_MIN, INT32_MAX})
    w.svarint(v);
  ByteReader r(b, "test");
  EXPECT_EQ(r.u8("a"), 0xab);
  EXPECT_EQ(r.u16("b"), 0xbeef);
  EXPECT_EQ(r.u32("c"), 0xdeadbeefu);
  EXPECT_EQ(r.i32("d"), -123456789);
  EXPECT_EQ(r.f32("e"), -1.5f);
  for (const std::uint32_t v : {0u, 127u, 128u, 16383u, 16384u, 0xffffffffu})
    EXPECT_EQ(r.varint("v"), v);
  for (const std::int32_t v : {0, -1, 1, -64, 64, INT32_MIN, INT32_MAX})
    EXPECT_EQ(r.svarint("s"), v);
  EXPECT_EQ(r.remaining(), 0u);
  EXPECT_THROW(r.u8("past the end"), Error);
}

TEST(ByteIo, RefusesTruncatedAndOverlongFields) {
  const Bytes three = {1, 2, 3};
  ByteReader r(three, "test");
  try {
    r.u32("size");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated (size"), std::string::npos) << e.what();
  }
  const Bytes overlong = {0x80, 0x80, 0x80, 0x80, 0x80, 0x01};
  ByteReader v(overlong, "test");
  EXPECT_THROW(v.varint("v"), Error);
  const Bytes block = {10, 0, 0, 0, 1, 2};
  ByteReader k(block, "test");
  EXPECT_THROW(k.block("b"), Error);
}

TEST(ImageCoding, PngRoundTripsExactly) {
  std::mt19937 rng(3);
  std::vector<std::uint8_t> g8(37 * 21);
  std::vector<std::uint16_t> g16(37 * 21);
  for (auto& v : g8)
    v = std::uint8_t(rng());
  for (auto& v : g16)
    v = std::uint16_t(rng());
  Bytes p8, p16;
  encode_png_gray8(g8, 37, 21, p8);
  encode_png_gray16(g16, 37, 21, p16, {6, true});
  std::vector<std::uint8_t> d8(g8.size());
  std::vector<std::uint16_t> d16(g16.size());
  decode_png_gray8(p8, 37, 21, d8);
  decode_png_gray16(p16, 37, 21, d16);
  EXPECT_EQ(d8, g8);
  EXPECT_EQ(d16, g16);
  // The wrong size, the wrong depth, a truncated image, not a PNG.
  EXPECT_THROW(decode_png_gray8(p8, 36, 21, std::span(d8).first(36 * 21)), Error);
  EXPECT_THROW(decode_png_gray8(p16, 37, 21, d8), Error);
  EXPECT_THROW(decode_png_gray8(std::span(p8).first(p8.size() / 2), 37, 21, d8), Error);
  const Bytes junk(100, 7);
  EXPECT_THROW(decode_png_gray8(junk, 37, 21, d8), Error);
  EXPECT_THROW(encode_png_gray8(g8, 38, 21, p8), Error);
}

TEST(ImageCoding, JpegIsCloseAndRefusesBadData) {
  const int w = 48, h = 32;
  std::vector<std::uint8_t> rgb(std::size_t(w * h * 3));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[std::size_t((y * w + x) * 3 + c)] = std::uint8_t(60 + 2 * x + y + 30 * c);
  JpegCoder jpeg;
  Bytes j;
  jpeg.encode(rgb, w, h, 95, j);
  std::vector<std::uint8_t> back(rgb.size());
  jpeg.decode(j, w, h, back);
  double err = 0;
  for (std::size_t k = 0; k < rgb.size(); ++k)
    err += std::abs(int(rgb[k]) - int(back[k]));
  EXPECT_LT(err / double(rgb.size()), 2.0);
  std::vector<std::uint8_t> wider(std::size_t((w + 16) * h * 3));
  EXPECT_THROW(jpeg.decode(j, w + 16, h, wider), Error);
  EXPECT_THROW(jpeg.decode(std::span(j).first(j.size() / 2), w, h, back), Error);
  EXPECT_THROW(jpeg.encode(rgb, w, h, 0, j), Error);
}

TEST(ImageCoding, GreyJpegIsCloseAndIsNotColour) {
  const int w = 48, h = 32;
  std::vector<std::uint8_t> grey(std::size_t(w * h)), rgb(std::size_t(w * h * 3), 90);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      grey[std::size_t(y * w + x)] = std::uint8_t(40 + 3 * x + 2 * y);
  JpegCoder jpeg;
  Bytes g, c;
  jpeg.encode_gray(grey, w, h, 90, g);
  jpeg.encode(rgb, w, h, 90, c);
  std::vector<std::uint8_t> back(grey.size());
  jpeg.decode_gray(g, w, h, back);
  double err = 0;
  for (std::size_t k = 0; k < grey.size(); ++k)
    err += std::abs(int(grey[k]) - int(back[k]));
  EXPECT_LT(err / double(grey.size()), 1.5);
  EXPECT_THROW(jpeg.decode_gray(c, w, h, back), Error) << "a colour JPEG is not a radius map";
  EXPECT_THROW(jpeg.decode_gray(std::span(g).first(g.size() / 2), w, h, back), Error);
}

TEST(LinkGrid, ShapeHasAsManyCellsAsTheDensitySays) {
  for (const double density : {1.0, 2.0})
    for (const std::size_t points : {500u, 5000u, 20000u}) {
      const GridShape g = grid_shape(points, 0.06, -0.05f, 0.35f, density);
      EXPECT_NEAR(double(g.cells()) / (density * double(points)), 1.0, 0.08) << points;
    }
  for (const std::size_t points : {500u, 5000u, 20000u}) {
    const GridShape g = grid_shape(points, 0.06, -0.05f, 0.35f);
    const double cells = double(g.cells());
    EXPECT_NEAR(cells / double(2 * points), 1.0, 0.08) << points;
    // Square cells: the width covers the circumference at R, the height the length.
    EXPECT_NEAR((2 * M_PI * 0.06 / g.width) / (0.4 / g.height), 1.0, 0.1);
  }
  EXPECT_TRUE(grid_shape(0, 0.06, 0, 0.3f).empty());
  EXPECT_EQ(scaled_side(100, 25), 50);
  EXPECT_EQ(scaled_side(100, 100), 100);
  EXPECT_EQ(scaled_side(3, 1), 1);
}

TEST(LinkGrid, FrameIsOrthonormalAndFollowsTheAxis) {
  ti::core::Link l;
  l.joint_rest_m = {0.1, 1.0, 0.2};
  l.tip_rest_m = {0.3, 0.7, 0.25};
  const LinkFrame f = link_frame(l);
  EXPECT_NEAR(f.axis.dot(f.e1), 0, 1e-6);
  EXPECT_NEAR(f.axis.dot(f.e2), 0, 1e-6);
  EXPECT_NEAR(f.e1.dot(f.e2), 0, 1e-6);
  EXPECT_NEAR(f.e1.norm(), 1, 1e-6);
  EXPECT_NEAR(f.axis.cross(f.e1).dot(f.e2), 1, 1e-6);
  EXPECT_NEAR((f.axis - (l.tip_rest_m - l.joint_rest_m).normalized().cast<float>()).norm(), 0,
              1e-6);
}

TEST(LinkGrid, TurnAngleIsAtan2WithinTheTurn) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> v(-2, 2);
  for (int k = 0; k < 100000; ++k) {
    const float x = v(rng), y = v(rng);
    double want = std::atan2(double(y), double(x));
    if (want < 0)
      want += 2 * M_PI;
    const float got = turn_angle(x, y);
    EXPECT_GE(got, 0.0f);
    EXPECT_LT(got, float(2 * M_PI));
    // Within 2e-5 rad, counting round the seam.
    const double d = std::abs(double(got) - want);
    ASSERT_LT(std::min(d, 2 * M_PI - d), 2e-5) << x << ", " << y;
  }
  EXPECT_EQ(turn_angle(0, 0), 0.0f);
  EXPECT_NEAR(turn_angle(0, 1), M_PI / 2, 2e-5);
  EXPECT_NEAR(turn_angle(-1, 0), M_PI, 2e-5);
}

TEST(LinkGrid, AtlasBoxesAreAlignedAndDisjoint) {
  const std::vector<Eigen::Vector2i> sizes = {{40, 70}, {0, 0},   {13, 5}, {100, 20},
                                              {17, 17}, {64, 64}, {1, 1}};
  const AtlasLayout a = pack_atlas(sizes);
  EXPECT_EQ(a.width % kAtlasAlign, 0);
  EXPECT_EQ(a.height % kAtlasAlign, 0);
  auto up = [](int v) { return (v + kAtlasAlign - 1) / kAtlasAlign * kAtlasAlign; };
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const AtlasBox& b = a.boxes[i];
    EXPECT_EQ(b.width, sizes[i].x());
    if (b.width == 0)
      continue;
    EXPECT_EQ(b.x % kAtlasAlign, 0);
    EXPECT_EQ(b.y % kAtlasAlign, 0);
    EXPECT_LE(b.x + up(b.width), a.width);
    EXPECT_LE(b.y + up(b.height), a.height);
    for (std::size_t k = 0; k < i; ++k) {
      const AtlasBox& o = a.boxes[k];
      if (o.width == 0)
        continue;
      const bool apart = b.x + up(b.width) <= o.x || o.x + up(o.width) <= b.x ||
                         b.y + up(b.height) <= o.y || o.y + up(o.height) <= b.y;
      EXPECT_TRUE(apart) << i << " overlaps " << k;
    }
  }
  EXPECT_EQ(pack_atlas(std::vector<Eigen::Vector2i>{}).pixels(), 0u);
}

TEST(LinkGrid, ClosingFillsHolesAndKeepsTheOutline) {
  const std::vector<Eigen::Vector2i> sizes = {{20, 12}};
  const AtlasLayout a = pack_atlas(sizes);
  std::vector<std::uint8_t> mask(a.pixels(), 0);
  const auto at = [&](int i, int j) -> std::uint8_t& {
    return mask[std::size_t(a.boxes[0].y + j) * std::size_t(a.width) +
                std::size_t(a.boxes[0].x + i)];
  };
  // A band over rows 3..8 and every column (round the seam), with single-cell holes.
  for (int j = 3; j <= 8; ++j)
    for (int i = 0; i < 20; ++i)
      at(i, j) = (i + j) % 3 != 0;
  close_mask(a, mask, 1);
  for (int j = 0; j < 12; ++j)
    for (int i = 0; i < 20; ++i)
      EXPECT_EQ(at(i, j), j >= 3 && j <= 8) << i << "," << j;
  // Nothing outside the box changes, and 0 iterations change nothing.
  std::vector<std::uint8_t> copy = mask;
  close_mask(a, mask, 0);
  EXPECT_EQ(copy, mask);
}

TEST(LinkGrid, SmoothingAveragesNoiseAndLeavesEmptyCells) {
  const std::vector<Eigen::Vector2i> sizes = {{30, 20}};
  const AtlasLayout a = pack_atlas(sizes);
  std::vector<std::uint32_t> weight(a.pixels(), 0);
  std::vector<float> values(a.pixels(), -1);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 1);
  double before = 0, after = 0;
  int n = 0;
  for (int j = 0; j < 20; ++j)
    for (int i = 0; i < 30; ++i) {
      const std::size_t k =
          std::size_t(a.boxes[0].y + j) * std::size_t(a.width) + std::size_t(a.boxes[0].x + i);
      if ((i * 7 + j) % 5 == 0)
        continue;  // empty
      weight[k] = 1 + std::uint32_t(i % 3);
      values[k] = 10 + noise(rng);
    }
  std::vector<float> smoothed = values;
  smooth_cells(a, weight, smoothed, 3);
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!weight[k]) {
      EXPECT_EQ(smoothed[k], values[k]);
      continue;
    }
    before += (values[k] - 10) * (values[k] - 10);
    after += (smoothed[k] - 10) * (smoothed[k] - 10);
    ++n;
  }
  EXPECT_LT(std::sqrt(after / n), 0.3 * std::sqrt(before / n));
  // A constant stays constant; radius 0 changes nothing.
  std::vector<float> flat(a.pixels(), 5);
  smooth_cells(a, weight, flat, 3);
  for (std::size_t k = 0; k < flat.size(); ++k)
    EXPECT_NEAR(flat[k], 5, 1e-5);
  std::vector<float> same = values;
  smooth_cells(a, weight, same, 0);
  EXPECT_EQ(same, values);
}

TEST(LinkGrid, FillsEmptyCellsFromTheNearestAlongRowsThenRows) {
  const std::vector<Eigen::Vector2i> sizes = {{6, 3}};
  const AtlasLayout a = pack_atlas(sizes);
  std::vector<std::uint16_t> img(a.pixels(), 0);
  std::vector<std::uint8_t> mask(a.pixels(), 0);
  auto at = [&](int i, int j) { return std::size_t(j) * std::size_t(a.width) + std::size_t(i); };
  // Row 0: filled at 1 (value 10) and 4 (value 40); rows 1-2 empty.
  img[at(1, 0)] = 10;
  img[at(4, 0)] = 40;
  mask[at(1, 0)] = mask[at(4, 0)] = 1;
  fill_empty_cells<std::uint16_t>(a, mask, img, 1, true);
  // Column 0 is 1 from column 1 and, round the seam, 2 from column 4: 10. Column 2: 10 (tie
  // to the left), 3: 40, 5: 40.
  const std::vector<int> row0 = {10, 10, 10, 40, 40, 40};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_EQ(img[at(i, j)], row0[std::size_t(i)]) << i << "," << j;
  // The padding copies the last column and row.
  EXPECT_EQ(img[at(10, 2)], 40);
  EXPECT_EQ(img[at(3, 12)], 40);
}

TEST(PoseCoding, QuantisesFinelyAndDeltasRoundTrip) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  auto random_pose = [&](int links) {
    ti::core::Pose p;
    p.root_position_m = {n(rng), 1 + n(rng), n(rng)};
    for (int l = 0; l < links; ++l)
      p.local_rotations.push_back(Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized());
    return p;
  };
  const ti::core::Pose a = random_pose(5);
  const ti::core::Pose back = dequantise_pose(quantise_pose(a));
  EXPECT_LT((back.root_position_m - a.root_position_m).cwiseAbs().maxCoeff(),
            0.5 * kPositionStep + 1e-12);
  for (int l = 0; l < 5; ++l)
    EXPECT_LT(
        back.local_rotations[std::size_t(l)].angularDistance(a.local_rotations[std::size_t(l)]),
        3e-4);
  ti::core::Pose bad = a;
  bad.root_position_m.x() = NAN;
  EXPECT_THROW(quantise_pose(bad), Error);
}

// Delta poses: a random walk with velocity, coded and decoded by two PoseCoders. The decoder
// rebuilds exactly what the encoder says, within the tolerance of the exact pose, in few bits.
TEST(PoseCoding, DeltaPosesRoundTripWithinTheTolerance) {
  const CylinderBody body;
  const int links = body.skeleton.size();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  ti::core::Pose pose;
  pose.root_position_m = {0.1, 1.0, -0.2};
  pose.local_rotations.assign(std::size_t(links), Eigen::Quaterniond::Identity());
  std::vector<Eigen::Vector3d> velocity(std::size_t(links), Eigen::Vector3d::Zero());
  const int tolerance = 5;  // 0.5 mm
  PoseCoder enc, dec;
  enc.reset(body.skeleton, quantise_pose(pose), tolerance);
  dec.reset(body.skeleton, quantise_pose(pose), tolerance);
  std::size_t bytes = 0;
  for (int f = 0; f < 200; ++f) {
    pose.root_position_m +=
        Eigen::Vector3d(0.01, 0, 0.005) + 0.002 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    for (int l = 0; l < links; ++l) {
      Eigen::Vector3d& v = velocity[std::size_t(l)];
      v = 0.9 * v + 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      // A whole turn now and then: w changes sign and the largest component changes.
      const Eigen::Vector3d step = l == 0 ? Eigen::Vector3d(0, 0.3, 0) : v;
      pose.local_rotations[std::size_t(l)] =
          (pose.local_rotations[std::size_t(l)] *
           Eigen::Quaterniond(Eigen::AngleAxisd(step.norm(), step.normalized())))
              .normalized();
    }
    Bytes section;
    const ti::core::Pose back = enc.encode(pose, section);
    bytes += section.size();
    ByteReader r(section, "test");
    const ti::core::Pose decoded = dec.decode(section, r);
    ASSERT_EQ(decoded.root_position_m, back.root_position_m) << f;
    for (int l = 0; l < links; ++l)
      ASSERT_EQ(decoded.local_rotations[std::size_t(l)].coeffs(),
                back.local_rotations[std::size_t(l)].coeffs())
          << f << " " << l;
    EXPECT_LE((back.root_position_m - pose.root_position_m).cwiseAbs().maxCoeff(),
              (0.5 * tolerance + 0.5) * kPositionStep + 1e-12);
    // Each global rotation within about a step (each component within half a step, the left-out
    // one near): a local one within its own and its parent's.
    const auto want = ti::core::global_rotations(body.skeleton, pose);
    const auto got = ti::core::global_rotations(body.skeleton, back);
    for (int l = 0; l < links; ++l)
      EXPECT_LT(got[std::size_t(l)].angularDistance(want[std::size_t(l)]),
                4.0 * enc.rotation_step(l) / kRotationScale + 1e-4)
          << f << " " << l;
  }
  // Far below the 4 x 16-bit components of a key frame's pose.
  EXPECT_LT(double(bytes) / 200, 2.0 * links + 6);
  // A corrupt section gives a pose or an error, never a crash.
  for (int k = 0; k < 200; ++k) {
    Bytes junk(std::size_t(1 + rng() % 40));
    for (auto& b : junk)
      b = std::uint8_t(rng());
    PoseCoder d = dec;
    ByteReader r(junk, "test");
    try {
      d.decode(junk, r);
    } catch (const Error&) {
    }
  }
}

TEST(BinaryCoder, RoundTripsSkewedBitsNearTheirEntropy) {
  std::mt19937 rng(3);
  std::vector<int> bits;
  std::vector<std::int32_t> values;
  for (int k = 0; k < 20000; ++k)
    bits.push_back(std::bernoulli_distribution(0.05)(rng));
  std::geometric_distribution<int> g(0.3);
  for (int k = 0; k < 2000; ++k)
    values.push_back((rng() & 1 ? -1 : 1) * g(rng));
  values.push_back(INT32_MAX);
  values.push_back(-INT32_MAX);
  Bytes out = {0xaa};  // appends
  {
    BinaryEncoder e(out);
    AdaptiveBit c;
    for (const int b : bits)
      e.encode(b, c);
    SignedContext sc;
    for (const std::int32_t v : values)
      encode_signed(e, v, sc);
    e.finish();
  }
  ASSERT_EQ(out[0], 0xaa);
  EXPECT_NE(out.back(), 0);  // trailing zeros are left out
  BinaryDecoder d(std::span<const std::uint8_t>(out).subspan(1));
  AdaptiveBit c;
  for (std::size_t k = 0; k < bits.size(); ++k)
    ASSERT_EQ(d.decode(c), bits[k]) << k;
  SignedContext sc;
  for (std::size_t k = 0; k < values.size(); ++k) {
    std::int32_t v = 0;
    ASSERT_TRUE(decode_signed(d, v, sc));
    ASSERT_EQ(v, values[k]) << k;
  }
  // Against the order-0 entropy of what was coded (the bits', the values'; the two largest
  // values cost about 64 bits more).
  auto entropy_bits = [](const auto& xs) {
    std::map<std::int64_t, double> count;
    for (const auto x : xs)
      count[std::int64_t(x)] += 1;
    double h = 0;
    for (const auto& [x, c] : count)
      h -= c * std::log2(c / double(xs.size()));
    return h;
  };
  const double entropy_bytes = (entropy_bits(bits) + entropy_bits(values)) / 8;
  EXPECT_LT(double(out.size()), 1.08 * entropy_bytes + 8) << entropy_bytes;
  EXPECT_GT(double(out.size()), 0.95 * entropy_bytes) << entropy_bytes;
}

// Mean distance from each point of `a` to the nearest of `b` (brute force; small clouds).
double mean_nearest_mm(const ti::core::PointCloud& a, const ti::core::PointCloud& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); i += 3) {
    float best = 1e9f;
    for (std::size_t k = 0; k < b.size(); ++k)
      best = std::min(best, (a.position(i) - b.position(k)).squaredNorm());
    sum += std::sqrt(best);
  }
  return 1e3 * sum / double((a.size() + 2) / 3);
}

TEST(SkelCodec, KeyFrameRebuildsTheSurface) {
  const CylinderBody body;
  const ti::core::PointCloud cloud = body.rest();
  SkelEncoder enc(body.skeleton);
  Bytes frame;
  SkelEncodeStats st;
  enc.encode(cloud, ti::core::Pose::rest(body.skeleton), false, frame, &st);
  EXPECT_TRUE(st.key);
  EXPECT_EQ(st.coded_points, cloud.size());
  EXPECT_EQ(st.bytes, frame.size());
  SkelDecoder dec;
  SkelDecodedFrame out;
  ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
  EXPECT_TRUE(out.key);
  EXPECT_EQ(*out.skeleton, enc.skeleton());
  EXPECT_GT(out.cloud.size(), cloud.size() / 2);
  EXPECT_LT(mean_nearest_mm(out.cloud, cloud), 3.0);
  EXPECT_LT(mean_nearest_mm(cloud, out.cloud), 4.0);
}

TEST(SkelCodec, MotionOnlyFollowsTheSkeleton) {
  const CylinderBody body;
  const ti::core::PointCloud rest = body.rest();
  SkelEncoderOptions o;
  o.residual_level = 0;
  SkelEncoder enc(body.skeleton, o);
  SkelDecoder dec;
  Bytes frame;
  SkelDecodedFrame out;
  enc.encode(rest, ti::core::Pose::rest(body.skeleton), false, frame);
  ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
  for (int k = 1; k <= 4; ++k) {
    const ti::core::Pose pose = moved_pose(body.skeleton, 0.2 * k);
    const auto t = ti::core::forward_kinematics(body.skeleton, pose);
    const ti::core::PointCloud moved = CylinderBody::move(rest, t, body.trunk_points());
    SkelEncodeStats st;
    enc.encode(moved, pose, false, frame, &st);
    EXPECT_FALSE(st.key);
    EXPECT_LT(frame.size(), 24u) << "a motion-only frame is the pose";
    ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
    EXPECT_FALSE(out.key);
    EXPECT_EQ(out.frame_number, std::uint32_t(k));
    EXPECT_LT(mean_nearest_mm(out.cloud, moved), 3.0) << k;
    // Within the tolerance (0.5 mm at the farthest point, about 0.5 m from the joints).
    for (int l = 0; l < 2; ++l)
      EXPECT_LT(out.pose.local_rotations[std::size_t(l)].angularDistance(
                    pose.local_rotations[std::size_t(l)]),
                2e-3);
  }
}

TEST(SkelCodec, ResidualsCarryWhatTheModelLacks) {
  const CylinderBody body;
  SkelDecoder dec;
  Bytes frame;
  SkelDecodedFrame out;
  double error[2], plain = 0;
  std::size_t bytes[2];
  const ti::core::Pose pose = moved_pose(body.skeleton, 0.3);
  const auto t = ti::core::forward_kinematics(body.skeleton, pose);
  const ti::core::PointCloud bulged = CylinderBody::move(body.rest(0.02), t, body.trunk_points());
  int k = 0;
  for (const int level : {0, 100}) {
    SkelEncoderOptions o;
    o.residual_level = level;
    SkelEncoder enc(body.skeleton, o);
    enc.encode(body.rest(), ti::core::Pose::rest(body.skeleton), false, frame);
    dec.reset();
    ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
    plain = mean_nearest_mm(body.rest(), out.cloud);
    enc.encode(bulged, pose, false, frame);
    ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
    EXPECT_EQ(out.residual_level, level);
    error[k] = mean_nearest_mm(bulged, out.cloud);
    bytes[k] = frame.size();
    ++k;
  }
  // The arm's front grew by 2 cm: without residuals that surface is missing (the mean is over
  // the whole body, the arm's front a sixth of it); with them the bulged body is about as near
  // the decoded points as the plain body was to its key frame's.
  EXPECT_GT(error[0], plain + 2.0) << "the plain body: " << plain << " mm";
  EXPECT_LT(error[1], plain + 0.5) << "the plain body: " << plain << " mm";
  EXPECT_GT(bytes[1], bytes[0]);
}

// The rest body with every point moved along its radius by Gaussian noise of `sigma_m`.
ti::core::PointCloud noisy(const CylinderBody& body, double sigma_m, std::mt19937& rng) {
  ti::core::PointCloud c = body.rest(0, 0.004);
  std::normal_distribution<double> noise(0, sigma_m);
  const std::size_t trunk = body.trunk_points(0.004);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const ti::core::Link& l = body.skeleton.links[i < trunk ? 0 : 1];
    const Eigen::Vector3d p = c.position(i).cast<double>(), a = l.axis_rest();
    Eigen::Vector3d radial = p - l.joint_rest_m;
    radial -= radial.dot(a) * a;
    c.set_position(i, (p + noise(rng) * radial.normalized()).cast<float>());
  }
  return c;
}

// Mean distance of points to the body's true surface (the nearer of its two cylinders).
double surface_error_mm(const CylinderBody& body, const ti::core::PointCloud& c) {
  double sum = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    double best = 1e9;
    for (const ti::core::Link& l : body.skeleton.links) {
      const Eigen::Vector3d d = c.position(i).cast<double>() - l.joint_rest_m, a = l.axis_rest();
      best = std::min(best, std::abs((d - d.dot(a) * a).norm() - l.radius_m));
    }
    sum += best;
  }
  return 1e3 * sum / double(std::max<std::size_t>(c.size(), 1));
}

TEST(SkelCodec, NoisyInputConvergesToTheSurface) {
  // Depth noise of 1 cm, as titrinocular depth has: the encoder measures it, smooths the radii
  // and filters them over time, so that the decoded surface is nearer the truth than any one
  // captured frame; without smoothing and filtering it follows the noise.
  const CylinderBody body;
  const ti::core::Pose rest = ti::core::Pose::rest(body.skeleton);
  double error[2] = {0, 0}, input = 0;
  for (int variant = 0; variant < 2; ++variant) {
    SkelEncoderOptions o;
    if (variant == 1)
      o.smoothing = 0, o.residual_memory = 0;
    SkelEncoder enc(body.skeleton, o);
    SkelDecoder dec;
    SkelDecodedFrame out;
    std::mt19937 rng(5);
    Bytes frame;
    for (int k = 0; k < 8; ++k) {
      const ti::core::PointCloud cloud = noisy(body, 0.01, rng);
      SkelEncodeStats st;
      enc.encode(cloud, rest, false, frame, &st);
      if (k == 0) {
        EXPECT_NEAR(st.model_noise_mm, 10, 3) << "the noise the encoder measures";
      }
      ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
      if (k == 7) {
        error[variant] = surface_error_mm(body, out.cloud);
        input = surface_error_mm(body, cloud);
      }
    }
  }
  EXPECT_GT(input, 7.0);
  EXPECT_LT(error[0], 0.5 * input) << "the captured frame: " << input << " mm";
  EXPECT_GT(error[1], 1.3 * error[0]) << "without smoothing and filtering";
  // Clean input is not smoothed: its noise is measured well below the threshold.
  SkelEncoder clean(body.skeleton);
  SkelEncodeStats st;
  Bytes frame;
  clean.encode(body.rest(0, 0.004), rest, false, frame, &st);
  EXPECT_LT(st.model_noise_mm, 1.0);
}

// The decoder's points written plainly from docs/bitstream.md, "Reconstruction": each shown
// cell as u x u points at the sub-cell centres, radius and colour bilinear between the cell
// and the neighbours towards the sub-cell, a neighbour counting when it is shown and its radius
// within `blend` of the cell's (the cell itself otherwise, and beyond the first and last rows),
// columns wrapping around.
void reference_points(const SkelModel& m, const std::vector<Eigen::Isometry3d>& transforms, int u,
                      double blend, std::vector<Eigen::Vector3d>& positions,
                      std::vector<Eigen::Vector3d>& colours) {
  const std::size_t pixels = m.atlas.pixels();
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    const AtlasBox& box = m.atlas.boxes[l];
    const auto at = [&](int i, int j) {
      return std::size_t(box.y + j) * std::size_t(m.atlas.width) + std::size_t(box.x + i);
    };
    const auto radius = [&](std::size_t k) { return m.state_radius[k] * 1e-4; };
    const LinkFrame& f = m.frames[l];
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i) {
        const std::size_t k = at(i, j);
        if (!m.on[k])
          continue;
        const auto neighbour = [&](int di, int dj) {
          if (j + dj < 0 || j + dj >= g.height)
            return k;
          const std::size_t n = at((i + di + g.width) % g.width, j + dj);
          return m.on[n] && std::abs(radius(n) - radius(k)) <= blend ? n : k;
        };
        for (int b = 0; b < u; ++b)
          for (int a = 0; a < u; ++a) {
            const double ox = (a + 0.5) / u - 0.5, oy = (b + 0.5) / u - 0.5;
            const int sx = ox < 0 ? -1 : 1, sy = oy < 0 ? -1 : 1;
            const double wx = std::abs(ox), wy = std::abs(oy);
            const std::size_t cell[4] = {k, neighbour(sx, 0), neighbour(0, sy), neighbour(sx, sy)};
            const double w[4] = {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy};
            double r = 0;
            Eigen::Vector3d c = Eigen::Vector3d::Zero();
            for (int t = 0; t < 4; ++t) {
              r += w[t] * radius(cell[t]);
              for (int ch = 0; ch < 3; ++ch)
                c[ch] += w[t] * m.state_colour[std::size_t(ch) * pixels + cell[t]];
            }
            const double theta = 2 * M_PI * (i * u + a + 0.5) / (g.width * u);
            const double h =
                g.h_min_m + (j * u + b + 0.5) * (g.h_max_m - g.h_min_m) / (g.height * u);
            const Eigen::Vector3d rest =
                f.origin_m.cast<double>() + h * f.axis.cast<double>() +
                r * (std::cos(theta) * f.e1.cast<double>() + std::sin(theta) * f.e2.cast<double>());
            positions.push_back(transforms[l] * rest);
            colours.push_back(c);
          }
      }
  }
}

TEST(SkelCodec, UpsamplingBlendsTheCellsOfOneSurface) {
  const CylinderBody body;
  SkelEncoder enc(body.skeleton);
  std::vector<Bytes> stream(2);
  enc.encode(body.rest(), ti::core::Pose::rest(body.skeleton), false, stream[0]);
  const ti::core::Pose pose = moved_pose(body.skeleton, 0.3);
  const auto t = ti::core::forward_kinematics(body.skeleton, pose);
  enc.encode(CylinderBody::move(body.rest(0.02), t, body.trunk_points()), pose, false, stream[1]);
  std::size_t one = 0;
  for (int u = 1; u <= 4; ++u) {
    SkelDecoderOptions o;
    o.upsample = u;
    SkelDecoder dec(o);
    SkelDecodedFrame out;
    for (const Bytes& frame : stream)
      ASSERT_EQ(dec.decode(frame, out), SkelDecodeStatus::kDecoded);
    std::vector<Eigen::Vector3d> positions, colours;
    reference_points(dec.model(), out.link_transforms, u, o.blend_limit_m, positions, colours);
    ASSERT_EQ(out.cloud.size(), positions.size()) << u;
    if (u == 1)
      one = positions.size();
    EXPECT_EQ(positions.size(), one * std::size_t(u * u));
    double worst_m = 0, worst_colour = 0;
    for (std::size_t p = 0; p < positions.size(); ++p) {
      worst_m = std::max(worst_m, (out.cloud.position(p).cast<double>() - positions[p]).norm());
      const ti::core::Rgb8 c = out.cloud.colour(p);
      const Eigen::Vector3d got(c.r, c.g, c.b);
      worst_colour = std::max(worst_colour, (got - colours[p]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst_m, 2e-5) << u;
    EXPECT_LE(worst_colour, 0.5 + 1e-3) << u;
  }
}

TEST(SkelCodec, LowerLevelsAreSmaller) {
  const CylinderBody body;
  const ti::core::Pose pose = moved_pose(body.skeleton, 0.3);
  const auto t = ti::core::forward_kinematics(body.skeleton, pose);
  const ti::core::PointCloud next = CylinderBody::move(body.rest(0.01), t, body.trunk_points());
  std::size_t last = 0;
  for (const int level : {100, 50, 25, 10}) {
    SkelEncoderOptions o;
    o.residual_level = level;
    SkelEncoder enc(body.skeleton, o);
    Bytes key, delta;
    enc.encode(body.rest(), ti::core::Pose::rest(body.skeleton), false, key);
    enc.encode(next, pose, false, delta);
    SkelDecoder dec;
    SkelDecodedFrame out;
    ASSERT_EQ(dec.decode(key, out), SkelDecodeStatus::kDecoded);
    ASSERT_EQ(dec.decode(delta, out), SkelDecodeStatus::kDecoded);
    if (last) {
      EXPECT_LT(delta.size(), last) << level;
    }
    last = delta.size();
  }
}

// A stream of a key frame and five delta frames at level 50.
std::vector<Bytes> stream(int frames = 6) {
  const CylinderBody body;
  SkelEncoderOptions o;
  o.residual_level = 50;
  SkelEncoder enc(body.skeleton, o);
  std::vector<Bytes> out;
  for (int k = 0; k < frames; ++k) {
    const ti::core::Pose pose = moved_pose(body.skeleton, 0.1 * k);
    const auto t = ti::core::forward_kinematics(body.skeleton, pose);
    Bytes f;
    enc.encode(CylinderBody::move(body.rest(0.002 * k), t, body.trunk_points()), pose, false, f);
    out.push_back(std::move(f));
  }
  return out;
}

TEST(SkelDecoderInput, DeltaFramesWaitForTheirKeyFrame) {
  const std::vector<Bytes> s = stream();
  SkelDecoder dec;
  SkelDecodedFrame out;
  EXPECT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kNeedKeyFrame);
  ASSERT_EQ(dec.decode(s[0], out), SkelDecodeStatus::kDecoded);
  ASSERT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kDecoded);
  // Frame 2 lost: 3 and later need a key frame.
  EXPECT_EQ(dec.decode(s[3], out), SkelDecodeStatus::kNeedKeyFrame);
  EXPECT_EQ(dec.decode(s[4], out), SkelDecodeStatus::kNeedKeyFrame);
  // The same key frame again starts a new chain.
  ASSERT_EQ(dec.decode(s[0], out), SkelDecodeStatus::kDecoded);
  EXPECT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kDecoded);
}

TEST(SkelDecoderInput, ConfigFramesCarryTheSkeletonAndLeaveTheChain) {
  const std::vector<Bytes> s = stream();
  const CylinderBody body;
  const Bytes config = config_of_key_frame(s[0]);
  EXPECT_EQ(parse_frame_header(config).type, SkelFrameType::kConfig);
  EXPECT_EQ(parse_frame_header(config).frame_number, 0u);
  const ti::core::Skeleton skeleton = read_config_frame(config);
  ASSERT_EQ(skeleton.size(), body.skeleton.size());
  for (int l = 0; l < skeleton.size(); ++l) {
    EXPECT_EQ(skeleton.links[std::size_t(l)].name, body.skeleton.links[std::size_t(l)].name);
    EXPECT_EQ(skeleton.links[std::size_t(l)].parent, body.skeleton.links[std::size_t(l)].parent);
  }
  EXPECT_EQ(config, config_frame(skeleton, 0));
  EXPECT_THROW(config_of_key_frame(s[1]), Error);  // a delta frame
  EXPECT_THROW(read_config_frame(s[0]), Error);    // a key frame
  // The decoder takes a config frame anywhere, without a cloud and without breaking the chain.
  SkelDecoder dec;
  SkelDecodedFrame out;
  EXPECT_EQ(dec.decode(config, out), SkelDecodeStatus::kConfig);
  EXPECT_EQ(*out.skeleton, skeleton);
  EXPECT_TRUE(out.cloud.empty());
  EXPECT_FALSE(dec.has_model());
  ASSERT_EQ(dec.decode(s[0], out), SkelDecodeStatus::kDecoded);
  EXPECT_EQ(dec.decode(config, out), SkelDecodeStatus::kConfig);
  EXPECT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kDecoded);
  EXPECT_FALSE(out.cloud.empty());
  // Truncated or flipped, it is refused.
  for (std::size_t n = 0; n < config.size(); ++n)
    EXPECT_THROW(dec.decode(std::span(config).first(n), out), Error) << n;
  Bytes flipped = config;
  flipped[20] ^= 0x10;
  EXPECT_THROW(dec.decode(flipped, out), Error);
  // A skeleton the bitstream cannot hold is refused when written.
  ti::core::Skeleton long_name = body.skeleton;
  long_name.links[0].name = std::string(kMaxNameBytes + 1, 'x');
  EXPECT_THROW(config_frame(long_name, 0), Error);
  EXPECT_THROW(SkelEncoder{long_name}, Error);
}

TEST(SkelDecoderInput, TruncatedAndFlippedFramesAreRefused) {
  const std::vector<Bytes> s = stream(3);
  for (const std::size_t f : {0u, 2u}) {
    for (std::size_t n = 0; n < s[f].size(); n += std::max<std::size_t>(1, s[f].size() / 97)) {
      SkelDecoder dec;
      SkelDecodedFrame out;
      if (f == 2) {
        ASSERT_EQ(dec.decode(s[0], out), SkelDecodeStatus::kDecoded);
        ASSERT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kDecoded);
      }
      EXPECT_THROW(dec.decode(std::span(s[f]).first(n), out), Error) << f << " " << n;
    }
    std::mt19937 rng(9);
    for (int k = 0; k < 50; ++k) {
      Bytes b = s[f];
      b[rng() % b.size()] ^= std::uint8_t(1u << (rng() % 8));
      SkelDecoder dec;
      SkelDecodedFrame out;
      if (f == 2) {
        ASSERT_EQ(dec.decode(s[0], out), SkelDecodeStatus::kDecoded);
        ASSERT_EQ(dec.decode(s[1], out), SkelDecodeStatus::kDecoded);
      }
      try {
        dec.decode(b, out);
        ADD_FAILURE() << "a flipped bit passed";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("tiskel frame"), std::string::npos) << e.what();
      }
    }
  }
}

// Bodies altered after the CRC was made again (as a lying encoder would): never a crash, an
// error or a frame.
TEST(SkelDecoderInput, ResealedGarbageNeverCrashes) {
  const std::vector<Bytes> s = stream(3);
  std::mt19937 rng(11);
  int decoded = 0, refused = 0;
  for (int k = 0; k < 600; ++k) {
    const std::size_t f = std::size_t(k % 3);
    Bytes b(s[f].begin(), s[f].end() - kSkelTrailerBytes);
    const int edits = 1 + int(rng() % 4);
    for (int e = 0; e < edits && b.size() > kSkelHeaderBytes; ++e) {
      const std::size_t at = kSkelHeaderBytes + rng() % (b.size() - kSkelHeaderBytes);
      if (rng() % 3 == 0)
        b.resize(at);
      else
        b[at] = std::uint8_t(rng());
    }
    end_frame(b);
    SkelDecoder dec;
    SkelDecodedFrame out;
    try {
      if (f > 0) {
        dec.decode(s[0], out);
        if (f > 1)
          dec.decode(s[1], out);
      }
      if (dec.decode(b, out) == SkelDecodeStatus::kDecoded)
        ++decoded;
    } catch (const Error&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(decoded + refused, 500);
}

TEST(SkelEncoderInput, RefusesBadOptionsAndPoses) {
  const CylinderBody body;
  SkelEncoderOptions o;
  o.residual_level = 101;
  EXPECT_THROW(SkelEncoder(body.skeleton, o), Error);
  o = {};
  o.jpeg_quality = 0;
  EXPECT_THROW(SkelEncoder(body.skeleton, o), Error);
  o = {};
  o.depth_step_mm = 30;
  EXPECT_THROW(SkelEncoder(body.skeleton, o), Error);
  SkelEncoder enc(body.skeleton);
  Bytes f;
  ti::core::Pose short_pose = ti::core::Pose::rest(body.skeleton);
  short_pose.local_rotations.pop_back();
  EXPECT_THROW(enc.encode(body.rest(), short_pose, false, f), Error);
}

}  // namespace
