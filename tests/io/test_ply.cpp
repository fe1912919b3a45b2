// The PLY reader and writer (io/ply.h).
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <random>
#include <string>

#include "common/random_cloud.h"
#include "io/ply.h"

using ti::core::PointCloud;
using ti::io::PlyFormat;
using ti::io::PlyStatus;

namespace {

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// A random cloud whose first points hold awkward floats: tiny, huge, negative zero.
PointCloud awkward_cloud(std::size_t n, bool with_cluster, unsigned seed = 1) {
  PointCloud c = ti::test::random_cloud(n, seed, with_cluster);
  if (n >= 3) {
    c.set_position(0, {1e-38f, -0.0f, 3.4e38f});
    c.set_position(1, {0.1f, 1.0f / 3.0f, -123456.789f});
  }
  return c;
}

template <typename T>
void put_be(std::string& s, T v) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  for (int i = sizeof(T) - 1; i >= 0; --i)
    s.push_back(static_cast<char>(b[i]));
}

}  // namespace

class PlyRoundTrip : public ::testing::TestWithParam<std::tuple<PlyFormat, bool>> {};

TEST_P(PlyRoundTrip, IsExact) {
  const auto [format, with_cluster] = GetParam();
  const PointCloud cloud = awkward_cloud(500, with_cluster);
  const auto bytes = ti::io::write_ply(cloud, {format, true, "round trip"});
  const auto r = ti::io::read_ply(bytes, true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  EXPECT_EQ(r.consumed, bytes.size());
  EXPECT_EQ(r.format, format);
  EXPECT_EQ(r.cloud, cloud);
  // Bit-exact, including the sign of zero.
  EXPECT_EQ(std::memcmp(r.cloud.xyz().data(), cloud.xyz().data(), cloud.xyz().size_bytes()), 0);
}

INSTANTIATE_TEST_SUITE_P(AllFormats, PlyRoundTrip,
                         ::testing::Combine(::testing::Values(PlyFormat::kAscii,
                                                              PlyFormat::kBinaryLittleEndian,
                                                              PlyFormat::kBinaryBigEndian),
                                            ::testing::Bool()));

TEST(Ply, ClusterCanBeLeftOut) {
  const PointCloud cloud = awkward_cloud(10, true);
  const auto r = ti::io::read_ply(ti::io::write_ply(cloud, {PlyFormat::kAscii, false, ""}), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete);
  EXPECT_FALSE(r.cloud.has_cluster());
  EXPECT_EQ(r.cloud.rgb().size(), cloud.rgb().size());
}

TEST(Ply, ReadsAsciiWithDoublesShortNamesExtrasAndFaces) {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info x\r\n"
      "element vertex 3\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
      "property float nx\r\nproperty uchar r\r\nproperty uchar g\r\nproperty uchar b\r\n"
      "property float confidence\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
      "0.5 -1.25 +2 0 255 128 0 0.9\r\n1e-3 2 3 1 1 2 3 1\r\n-0 0 0 0 0 0 0 0\r\n3 0 1 2\r\n";
  const auto r = ti::io::read_ply(bytes_of(text), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  ASSERT_EQ(r.cloud.size(), 3u);
  EXPECT_EQ(r.cloud.position(0), Eigen::Vector3f(0.5f, -1.25f, 2.0f));
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{255, 128, 0}));
  EXPECT_EQ(r.cloud.position(1), Eigen::Vector3f(1e-3f, 2, 3));
  EXPECT_EQ(r.cloud.colour(1), (ti::core::Rgb8{1, 2, 3}));
  EXPECT_EQ(r.consumed, text.size());
}

TEST(Ply, ReadsBigEndianDoublesWithListsInTheVertexElement) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\n"
      "property list uchar float extra\nproperty double y\nproperty double z\n"
      "property ushort red\nproperty ushort green\nproperty ushort blue\n"
      "element camera 1\nproperty float view_px\nend_header\n";
  for (int i = 0; i < 2; ++i) {
    put_be<double>(s, 1.5 + i);
    s.push_back(static_cast<char>(i + 1));  // list of i + 1 floats
    for (int k = 0; k <= i; ++k)
      put_be<float>(s, 9.0f);
    put_be<double>(s, -2.0);
    put_be<double>(s, 0.25);
    put_be<std::uint16_t>(s, 65535);
    put_be<std::uint16_t>(s, 0x8000);
    put_be<std::uint16_t>(s, 0x00ff);
  }
  put_be<float>(s, 1.0f);
  const auto r = ti::io::read_ply(bytes_of(s), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  ASSERT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.cloud.position(1), Eigen::Vector3f(2.5f, -2.0f, 0.25f));
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{255, 128, 0}));
  EXPECT_EQ(r.consumed, s.size());
}

TEST(Ply, ReadsPclPackedRgbAndFloatColours) {
  std::string packed =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty float rgb\nend_header\n";
  const float xyz[3] = {1, 2, 3};
  const float rgb = std::bit_cast<float>(std::uint32_t{0x00102030});
  packed.append(reinterpret_cast<const char*>(xyz), 12);
  packed.append(reinterpret_cast<const char*>(&rgb), 4);
  auto r = ti::io::read_ply(bytes_of(packed), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{0x10, 0x20, 0x30}));

  const std::string floats =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "property float red\nproperty float green\nproperty float blue\nend_header\n0 0 0 1 0.5 -3\n";
  r = ti::io::read_ply(bytes_of(floats), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{255, 128, 0}));
}

TEST(Ply, PointsWithoutColourAreWhite) {
  const std::string s =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "end_header\n1 2 3";  // no final newline
  const auto r = ti::io::read_ply(bytes_of(s), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{255, 255, 255}));
}

TEST(Ply, EveryPrefixIsNeedMoreOrTruncated) {
  for (PlyFormat format :
       {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian}) {
    const auto bytes = ti::io::write_ply(awkward_cloud(20, true), {format, true, ""});
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      const std::span<const std::uint8_t> prefix(bytes.data(), n);
      const auto partial = ti::io::read_ply(prefix, false);
      // An ASCII prefix that ends after a complete last line is itself a whole file.
      if (partial.status == PlyStatus::kComplete) {
        EXPECT_EQ(format, PlyFormat::kAscii);
        EXPECT_GE(n, bytes.size() - 2);
        continue;
      }
      ASSERT_EQ(partial.status, PlyStatus::kNeedMore) << "prefix " << n << ": " << partial.error;
      const auto eod = ti::io::read_ply(prefix, true);
      if (eod.status == PlyStatus::kComplete) {
        EXPECT_EQ(format, PlyFormat::kAscii);
        EXPECT_GE(n, bytes.size() - 2);
        continue;
      }
      ASSERT_EQ(eod.status, PlyStatus::kError) << "prefix " << n;
      EXPECT_EQ(eod.error.rfind("truncated", 0), 0u) << eod.error;
    }
  }
}

TEST(Ply, AbsurdCountIsRefusedWithoutAllocating) {
  const std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty float "
      "x\n"
      "property float y\nproperty float z\nend_header\n0123456789ab";
  // More than any file can hold: an error at once, even for a stream that may grow.
  for (bool end_of_data : {true, false}) {
    const auto r = ti::io::read_ply(bytes_of(s), end_of_data);
    ASSERT_EQ(r.status, PlyStatus::kError);
    EXPECT_EQ(r.error,
              "the header declares 'element vertex 18446744073709551615', more data than any file "
              "can hold");
  }
  // Large but possible: truncated at the end of the data, otherwise wait for it.
  std::string big = s;
  big.replace(big.find("18446744073709551615"), 20, "4000000000");
  const auto r = ti::io::read_ply(bytes_of(big), true);
  ASSERT_EQ(r.status, PlyStatus::kError);
  EXPECT_EQ(r.error.rfind("truncated: the header declares 'element vertex 4000000000' (at least "
                          "48000000000 bytes",
                          0),
            0u)
      << r.error;
  const auto streaming = ti::io::read_ply(bytes_of(big), false);
  EXPECT_EQ(streaming.status, PlyStatus::kNeedMore);
  EXPECT_EQ(streaming.min_bytes, 48000000000u + big.find("0123"));

  using namespace std::string_literals;
  const std::string lying_list =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty list uint float junk\nend_header\n"
      "\0\0\0\0\0\0\0\0\0\0\0\0\xff\xff\xff\x7f"s;
  const auto l = ti::io::read_ply(bytes_of(lying_list + std::string(16, '\0')), true);
  EXPECT_EQ(l.status, PlyStatus::kError);
}

TEST(Ply, MinBytesBoundsTheWholeFile) {
  const auto bytes =
      ti::io::write_ply(awkward_cloud(100, false), {PlyFormat::kBinaryLittleEndian, true, ""});
  const auto r = ti::io::read_ply(std::span<const std::uint8_t>(bytes.data(), 300), false);
  ASSERT_EQ(r.status, PlyStatus::kNeedMore);
  EXPECT_EQ(r.min_bytes, bytes.size());  // fixed-size binary: exact
}

TEST(Ply, MalformedHeadersAreNamed) {
  auto err = [](const std::string& s) { return ti::io::read_ply(bytes_of(s), true).error; };
  EXPECT_EQ(err("PLY\nformat ascii 1.0\n"), "not a PLY file (it does not start with 'ply')");
  EXPECT_EQ(err("ply\nelement vertex 1\nproperty float x\nend_header\n1\n"),
            "the PLY header has no 'format' line");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
            "header line 3: property before any element");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n"),
            "header line 4: unknown property type 'half'");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n"),
            "header line 3: expected 'element <name> <count>'");
  EXPECT_EQ(err("ply\nformat ascii 2.0\n"), "header line 2: unsupported PLY version '2.0'");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nbogus\nend_header\n"),
            "header line 3: unknown header keyword 'bogus'");
  EXPECT_EQ(
      err("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int i\nend_header\n1 0\n"),
      "the PLY file has no 'vertex' element");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float "
                "y\nend_header\n1 2\n"),
            "the 'vertex' element lacks a scalar 'z' property");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nelement vertex 5\nend_header\n"),
            "element 'vertex' declares 5 items but no property");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
            "truncated: the file ends inside the PLY header");
  EXPECT_EQ(err(std::string("ply\n") + std::string(2 << 20, 'c')),
            "no 'end_header' in the first 1048576 bytes");
}

TEST(Ply, BadAsciiValuesAreNamed) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  auto err = [&](const std::string& body) {
    return ti::io::read_ply(bytes_of(head + body), true).error;
  };
  EXPECT_EQ(err("0 0 0 1 2 3\n0 0 zero 1 2 3\n"),
            "element 'vertex' item 1, property 'z': bad value 'zero'");
  EXPECT_EQ(err("0 0 0 1 2 300\n0 0 0 1 2 3\n"),
            "element 'vertex' item 0, property 'blue': bad value '300'");
  EXPECT_EQ(err("0 0 0 1 2 3\n"),
            "truncated: the header declares 'element vertex 2' (at least 23 bytes of ascii data) "
            "but only 12 bytes follow the header");
}

TEST(Ply, ConcatenatedFilesAreReadOneByOne) {
  const auto a = ti::io::write_ply(awkward_cloud(7, false, 1), {PlyFormat::kAscii, true, ""});
  const auto b =
      ti::io::write_ply(awkward_cloud(9, false, 2), {PlyFormat::kBinaryLittleEndian, true, ""});
  std::vector<std::uint8_t> both(a);
  both.insert(both.end(), b.begin(), b.end());
  const auto r1 = ti::io::read_ply(both, false);
  ASSERT_EQ(r1.status, PlyStatus::kComplete);
  EXPECT_EQ(r1.consumed, a.size());
  EXPECT_EQ(r1.cloud.size(), 7u);
  const auto r2 = ti::io::read_ply(std::span<const std::uint8_t>(both).subspan(r1.consumed), false);
  ASSERT_EQ(r2.status, PlyStatus::kComplete);
  EXPECT_EQ(r2.cloud.size(), 9u);
}

TEST(Ply, RandomCorruptionNeverCrashes) {
  std::mt19937 rng(42);
  for (PlyFormat format :
       {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian}) {
    const auto good = ti::io::write_ply(awkward_cloud(30, true), {format, true, ""});
    for (int trial = 0; trial < 1500; ++trial) {
      auto bad = good;
      const int edits = 1 + trial % 4;
      for (int e = 0; e < edits; ++e) {
        // Aim half of the edits at the header, where they do the most damage.
        const std::size_t limit = (trial & 1) ? 200 : bad.size();
        bad[rng() % std::min(limit, bad.size())] = static_cast<std::uint8_t>(rng());
      }
      if (trial % 5 == 0)
        bad.resize(rng() % bad.size());
      const auto r = ti::io::read_ply(bad, trial % 3 != 0);
      if (r.status == PlyStatus::kComplete) {
        EXPECT_LE(r.consumed, bad.size());
        EXPECT_LE(r.cloud.size(), bad.size());
        // Whatever was accepted survives a write/read round trip (bytes, so NaN compares).
        const auto again = ti::io::read_ply(ti::io::write_ply(r.cloud, {}), true);
        ASSERT_EQ(again.status, PlyStatus::kComplete);
        ASSERT_EQ(again.cloud.size(), r.cloud.size());
        if (!r.cloud.empty()) {
          EXPECT_EQ(std::memcmp(again.cloud.xyz().data(), r.cloud.xyz().data(),
                                r.cloud.xyz().size_bytes()),
                    0);
        }
      } else if (r.status == PlyStatus::kError) {
        EXPECT_FALSE(r.error.empty());
      }
    }
  }
}

TEST(Ply, StrictAboutTheHeaderLines) {
  auto err = [](const std::string& s) { return ti::io::read_ply(bytes_of(s), true).error; };
  const std::string body =
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  EXPECT_EQ(err("ply\rformat ascii 1.0\r" + body),
            "the PLY header uses CR-only line ends; PLY needs LF or CR LF");
  EXPECT_EQ(err("ply\nformat ascii 1.0\nformat binary_little_endian 1.0\n" + body),
            "header line 3: a second 'format' line");
  EXPECT_EQ(err("ply\nformat ascii 1.0\n" + body + "end_header now\n1 2 3\n"),
            "header line 7: unexpected text after 'end_header'");
  EXPECT_EQ(err("ply\nformat ascii 1.0\n" + body + "end_header\n1 +-2 3\n"),
            "element 'vertex' item 0, property 'y': bad value '+-2'");
  EXPECT_EQ(err("ply\nformat ascii 1.0\n" + body +
                "property list char int junk\nend_header\n1 2 3 -4 0 0 0 0\n"),
            "element 'vertex' item 0, property 'junk': negative list count -4");
}

TEST(Ply, IntegerColourTypesOtherThanUcharAndUshortAreClamped) {
  const std::string s =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty char red\nproperty int green\nproperty uint blue\n"
      "end_header\n0 0 0 -1 300 7\n0 0 0 100 -5 4000000000\n";
  const auto r = ti::io::read_ply(bytes_of(s), true);
  ASSERT_EQ(r.status, PlyStatus::kComplete) << r.error;
  EXPECT_EQ(r.cloud.colour(0), (ti::core::Rgb8{0, 255, 7}));
  EXPECT_EQ(r.cloud.colour(1), (ti::core::Rgb8{100, 0, 255}));
}
