// Copying an image plane between row layouts: the tightly packed rows of the project's cluster
// types (docs/media-types.md) and the padded rows of video/x-raw (GStreamer rounds GRAY8 and RGB
// rows up to a multiple of 4 bytes, so a GRAY8 image 321 pixels wide has rows 324 bytes apart).
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace ti::capture {

// Copies `rows` rows of `row_bytes` bytes from `src` (rows `src_stride` bytes apart) to `dst`
// (rows `dst_stride` bytes apart); the padding bytes after each destination row are set to 0.
// Throws core::Error when a stride is smaller than `row_bytes` or a span is too small for the
// rows, so that a wrong size is an error instead of an out-of-bounds access.
void copy_plane(std::span<const std::uint8_t> src, std::size_t src_stride,
                std::span<std::uint8_t> dst, std::size_t dst_stride, std::size_t row_bytes,
                std::size_t rows);

// Bytes needed for `rows` rows `stride` apart of which the last holds `row_bytes` (0 when rows
// is 0).
inline std::size_t plane_bytes(std::size_t stride, std::size_t row_bytes, std::size_t rows) {
  return rows == 0 ? 0 : stride * (rows - 1) + row_bytes;
}

}  // namespace ti::capture
