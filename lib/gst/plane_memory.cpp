#include "gst/plane_memory.h"

#include "capture/plane.h"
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

}  // namespace ti::gst
