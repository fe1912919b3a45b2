#include "gst/plane_memory.h"

#include <optional>

#include "capture/plane.h"
#include "gst/buffer_views.h"
#include "gst/scoped_map.h"

namespace ti::gst {

GstMemory* copy_plane_to_memory(std::span<const std::uint8_t> src, std::size_t src_stride,
                                std::size_t row_bytes, std::size_t rows, std::size_t dst_stride) {
  if (dst_stride == 0)
    dst_stride = row_bytes;
  GstMemory* mem = gst_allocator_alloc(nullptr, dst_stride * rows, nullptr);
  if (!mem)
    return nullptr;
  try {
    const ScopedMemoryMap map(mem, GST_MAP_WRITE);
    if (!map.ok()) {
      gst_memory_unref(mem);
      return nullptr;
    }
    capture::copy_plane(src, src_stride, map.bytes(), dst_stride, row_bytes, rows);
  } catch (...) {
    gst_memory_unref(mem);
    throw;
  }
  return mem;
}

GstMemory* packed_plane_memory(const GstVideoInfo& info, GstBuffer* buffer) {
  const gsize row = gsize(GST_VIDEO_INFO_COMP_PSTRIDE(&info, 0)) * GST_VIDEO_INFO_WIDTH(&info);
  const gsize rows = GST_VIDEO_INFO_HEIGHT(&info);
  const gsize size = row * rows;
  std::optional<ScopedVideoFrame> frame;
  frame.emplace(info, buffer, GST_MAP_READ);
  const gsize stride = frame->stride(0);
  if (stride == row) {
    // Tight rows: share the buffer's memory.
    const gsize offset = GST_VIDEO_INFO_PLANE_OFFSET(&frame->get()->info, 0);
    frame.reset();
    GstBuffer* region = gst_buffer_copy_region(buffer, GST_BUFFER_COPY_MEMORY, offset, size);
    GstMemory* mem = region ? gst_buffer_get_all_memory(region) : nullptr;
    if (region)
      gst_buffer_unref(region);
    if (mem && gst_memory_get_sizes(mem, nullptr, nullptr) == size)
      return mem;
    if (mem)
      gst_memory_unref(mem);
    frame.emplace(info, buffer, GST_MAP_READ);
  }
  return copy_plane_to_memory({frame->plane(0), capture::plane_bytes(stride, row, rows)}, stride,
                              row, rows);
}

}  // namespace ti::gst
