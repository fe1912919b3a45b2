#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cstring>

#include "core/error.h"
#include "gst/cloud_buffer.h"
#include "gst/cloud_layout.h"

using ti::core::PointCloud;

namespace {

PointCloud small_cloud(bool with_cluster) {
  PointCloud c;
  c.set_has_cluster(with_cluster);
  for (int i = 0; i < 5; ++i)
    c.push_back({0.1f * i, 1.0f + i, -0.5f * i},
                {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(50 + i),
                 static_cast<std::uint8_t>(200 - i)},
                static_cast<std::uint8_t>(i + 3));
  return c;
}

std::vector<std::uint8_t> layout_of(const PointCloud& c) {
  std::vector<std::uint8_t> bytes(ti::gst::cloud_layout_bytes(c.size(), c.has_cluster()));
  ti::gst::write_cloud_layout(c, bytes);
  return bytes;
}

}  // namespace

TEST(CloudLayout, HeaderFieldsAreWhereTheDocsSay) {
  const auto bytes = layout_of(small_cloud(true));
  ASSERT_EQ(bytes.size(), 32u + 5 * 16);
  EXPECT_EQ(std::memcmp(bytes.data(), "TICL", 4), 0);
  EXPECT_EQ(bytes[4] | bytes[5] << 8, 1);   // version
  EXPECT_EQ(bytes[6] | bytes[7] << 8, 32);  // header size
  EXPECT_EQ(bytes[8], 1);                   // flags: cluster
  EXPECT_EQ(bytes[12], 5);                  // count
  float x1;
  std::memcpy(&x1, bytes.data() + 32 + 12, 4);
  EXPECT_EQ(x1, 0.1f);
  EXPECT_EQ(bytes[32 + 60 + 3 * 2 + 1], 52);  // green of point 2
  EXPECT_EQ(bytes[32 + 75 + 4], 7);           // cluster of point 4
}

TEST(CloudLayout, RoundTrips) {
  for (bool with_cluster : {false, true}) {
    const PointCloud c = small_cloud(with_cluster);
    const auto bytes = layout_of(c);
    std::string err;
    const auto view = ti::gst::parse_cloud_layout(bytes, &err);
    ASSERT_TRUE(view) << err;
    EXPECT_EQ(view->to_cloud(), c);
    EXPECT_EQ(view->position(3), c.position(3));
    EXPECT_EQ(view->colour(2), c.colour(2));
  }
  const auto empty = layout_of(PointCloud());
  EXPECT_EQ(empty.size(), 32u);
  EXPECT_EQ(ti::gst::parse_cloud_layout(empty, nullptr)->count, 0u);
}

TEST(CloudLayout, SizeThatDisagreesWithTheHeaderIsAnError) {
  const auto good = layout_of(small_cloud(true));
  for (std::size_t n = 0; n < good.size() + 20; ++n) {
    if (n == good.size())
      continue;
    std::vector<std::uint8_t> bytes(good.begin(), good.begin() + std::min(n, good.size()));
    bytes.resize(n, 0);
    std::string err;
    EXPECT_FALSE(ti::gst::parse_cloud_layout(bytes, &err)) << n;
    EXPECT_FALSE(err.empty());
  }
  std::string err;
  auto lying = good;
  lying[12] = 0xff, lying[13] = 0xff, lying[14] = 0xff, lying[15] = 0xff;  // 4 billion points
  EXPECT_FALSE(ti::gst::parse_cloud_layout(lying, &err));
  EXPECT_EQ(err,
            "cloud buffer of 112 bytes disagrees with its header (4294967295 points with cluster "
            "index need 68719476752 bytes)");
}

TEST(CloudLayout, BadMagicVersionFlagsAreErrors) {
  const auto good = layout_of(small_cloud(false));
  std::string err;
  auto b = good;
  b[0] = 'X';
  EXPECT_FALSE(ti::gst::parse_cloud_layout(b, &err));
  EXPECT_EQ(err, "cloud buffer: bad magic (not TICL)");
  b = good;
  b[4] = 2;
  EXPECT_FALSE(ti::gst::parse_cloud_layout(b, &err));
  EXPECT_EQ(err, "cloud buffer: unsupported version 2");
  b = good;
  b[9] = 1;
  EXPECT_FALSE(ti::gst::parse_cloud_layout(b, &err));
  EXPECT_EQ(err, "cloud buffer: unknown flags 256");
  b = good;
  b[6] = 8;
  EXPECT_FALSE(ti::gst::parse_cloud_layout(b, &err));
  EXPECT_EQ(err, "cloud buffer: header size 8 is less than 32");
}

TEST(CloudLayout, LargerHeadersAreSkipped) {
  // A future version-1 writer may append header fields; readers skip them.
  const PointCloud c = small_cloud(false);
  auto bytes = layout_of(c);
  bytes.insert(bytes.begin() + 32, 8, 0xee);
  bytes[6] = 40;
  const auto view = ti::gst::parse_cloud_layout(bytes, nullptr);
  ASSERT_TRUE(view);
  EXPECT_EQ(view->to_cloud(), c);
}

TEST(CloudBuffer, GstBufferRoundTripAndErrors) {
  const PointCloud c = small_cloud(true);
  GstBuffer* buf = ti::gst::cloud_to_buffer(c);
  EXPECT_EQ(gst_buffer_get_size(buf), ti::gst::cloud_layout_bytes(5, true));
  EXPECT_EQ(ti::gst::cloud_from_buffer(buf), c);
  gst_buffer_set_size(buf, gst_buffer_get_size(buf) - 1);
  EXPECT_THROW(ti::gst::cloud_from_buffer(buf), ti::core::Error);
  gst_buffer_unref(buf);
}
