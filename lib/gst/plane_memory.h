// A new GstMemory holding a copy of an image plane in another row layout: the copy an element
// makes when it cannot share its input's memory (ticlustermux for a padded camera frame,
// tistudiosrc for a rendered image). The rows are copied by ti::capture::copy_plane.
// Thread-safety: plain functions.
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>

#include <cstddef>
#include <cstdint>
#include <span>

namespace ti::gst {

// `rows` rows of `row_bytes` bytes from `src` (rows `src_stride` apart) in a new memory whose rows
// are `dst_stride` apart (0: `row_bytes`), padding zeroed; nullptr when the memory cannot be
// allocated or mapped. Throws core::Error when `src` is too small for the rows.
GstMemory* copy_plane_to_memory(std::span<const std::uint8_t> src, std::size_t src_stride,
                                std::size_t row_bytes, std::size_t rows,
                                std::size_t dst_stride = 0);

// Plane 0 of the video frame in `buffer` (laid out as `info` says) in one memory without row
// padding, as the project's cluster types carry an image: the buffer's own memory, shared, when
// its rows are already tight, else a copy. For one-plane formats (GRAY8, RGB). nullptr when the
// copy cannot be allocated; throws core::Error when `buffer` cannot be mapped as `info` says.
GstMemory* packed_plane_memory(const GstVideoInfo& info, GstBuffer* buffer);

}  // namespace ti::gst
