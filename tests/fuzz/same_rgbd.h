// For the rgbd-rlez fuzz targets: whether two frames hold the same pixels, bit for bit.
#pragma once

#include <cstddef>
#include <cstring>

#include "core/rgbd_frame.h"

namespace ti::fuzz {

inline bool same(const core::RgbdFrame& a, const core::RgbdFrame& b) {
  if (a.width() != b.width() || a.height() != b.height())
    return false;
  for (int y = 0; y < a.height(); ++y)
    if (std::memcmp(a.depth_mm.ptr(y), b.depth_mm.ptr(y), 2 * std::size_t(a.width())) != 0 ||
        std::memcmp(a.colour.ptr(y), b.colour.ptr(y), 3 * std::size_t(a.width())) != 0)
      return false;
  return true;
}

}  // namespace ti::fuzz
