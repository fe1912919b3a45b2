#include "plane.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "core/error.h"

namespace ti::capture {

void copy_plane(std::span<const std::uint8_t> src, std::size_t src_stride,
                std::span<std::uint8_t> dst, std::size_t dst_stride, std::size_t row_bytes,
                std::size_t rows) {
  if (src_stride < row_bytes || dst_stride < row_bytes)
    throw core::Error("copy_plane: stride smaller than a row of " + std::to_string(row_bytes) +
                      " bytes");
  if (src.size() < plane_bytes(src_stride, row_bytes, rows))
    throw core::Error("copy_plane: source of " + std::to_string(src.size()) + " bytes, " +
                      std::to_string(rows) + " rows of " + std::to_string(row_bytes) +
                      " bytes need " + std::to_string(plane_bytes(src_stride, row_bytes, rows)));
  if (dst.size() < plane_bytes(dst_stride, row_bytes, rows))
    throw core::Error("copy_plane: destination of " + std::to_string(dst.size()) + " bytes, " +
                      std::to_string(rows) + " rows of " + std::to_string(row_bytes) +
                      " bytes need " + std::to_string(plane_bytes(dst_stride, row_bytes, rows)));
  if (src_stride == row_bytes && dst_stride == row_bytes) {
    if (rows > 0)
      std::memcpy(dst.data(), src.data(), row_bytes * rows);
    return;
  }
  for (std::size_t y = 0; y < rows; ++y) {
    std::uint8_t* d = dst.data() + y * dst_stride;
    std::memcpy(d, src.data() + y * src_stride, row_bytes);
    // The padding of the last row may lie past the end of a buffer sized by plane_bytes().
    const std::size_t pad =
        std::min(dst_stride - row_bytes, dst.size() - (y * dst_stride + row_bytes));
    if (pad > 0)
      std::memset(d + row_bytes, 0, pad);
  }
}

}  // namespace ti::capture
