// copy_plane(): repacking rows between strides.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "capture/plane.h"
#include "core/error.h"

using ti::capture::copy_plane;
using ti::capture::plane_bytes;

TEST(Plane, PacksAndPadsRows) {
  // A GRAY8 image 321 x 3 in raw video (rows 324 bytes apart) to tight rows and back.
  const std::size_t w = 321, h = 3, padded = 324;
  std::vector<std::uint8_t> raw(padded * h, 0xEE);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      raw[y * padded + x] = std::uint8_t(x * 7 + y * 13);
  std::vector<std::uint8_t> tight(w * h);
  copy_plane(raw, padded, tight, w, w, h);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x)
      ASSERT_EQ(tight[y * w + x], std::uint8_t(x * 7 + y * 13)) << x << "," << y;
  std::vector<std::uint8_t> back(padded * h, 0xAA);
  copy_plane(tight, w, back, padded, w, h);
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x)
      ASSERT_EQ(back[y * padded + x], raw[y * padded + x]);
    for (std::size_t x = w; x < padded; ++x)
      EXPECT_EQ(back[y * padded + x], 0) << "padding is cleared";
  }
}

TEST(Plane, TooSmallIsAnErrorNotAnOverrun) {
  std::vector<std::uint8_t> src(100), dst(100);
  EXPECT_THROW(copy_plane(src, 10, dst, 10, 10, 11), ti::core::Error);
  EXPECT_THROW(copy_plane(src, 10, dst, 20, 10, 6), ti::core::Error);
  EXPECT_THROW(copy_plane(src, 8, dst, 10, 10, 2), ti::core::Error);
  // The last row needs no padding after it.
  std::vector<std::uint8_t> exact(plane_bytes(12, 10, 3));
  EXPECT_EQ(exact.size(), 34u);
  EXPECT_NO_THROW(copy_plane(src, 10, exact, 12, 10, 3));
}
