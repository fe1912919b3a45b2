// Scoped mappings of a GstBuffer (read), one GstMemory (read or write) or the front of a
// GstAdapter, so that an exception between map and unmap cannot leave memory mapped.
// Thread-safety: as the mapped object; one instance belongs to one thread.
#pragma once

#include <gst/base/gstadapter.h>
#include <gst/gst.h>

#include <cstddef>
#include <cstdint>
#include <span>

namespace ti::gst {

class ScopedBufferMap {
 public:
  // GST_MAP_WRITE (or READWRITE) for a writable buffer's bytes through data().
  explicit ScopedBufferMap(GstBuffer* buffer, GstMapFlags flags = GST_MAP_READ) : buffer_(buffer) {
    ok_ = gst_buffer_map(buffer_, &map_, flags);
  }
  ~ScopedBufferMap() {
    if (ok_)
      gst_buffer_unmap(buffer_, &map_);
  }
  ScopedBufferMap(const ScopedBufferMap&) = delete;
  ScopedBufferMap& operator=(const ScopedBufferMap&) = delete;

  bool ok() const { return ok_; }
  std::span<const std::uint8_t> bytes() const {
    return ok_ ? std::span<const std::uint8_t>(map_.data, map_.size)
               : std::span<const std::uint8_t>();
  }
  // Writable only when mapped with GST_MAP_WRITE.
  std::uint8_t* data() const { return ok_ ? map_.data : nullptr; }
  std::size_t size() const { return ok_ ? map_.size : 0; }

 private:
  GstBuffer* buffer_;
  GstMapInfo map_{};
  bool ok_ = false;
};

// Maps one memory block for reading or writing (flags GST_MAP_READ / GST_MAP_WRITE).
class ScopedMemoryMap {
 public:
  ScopedMemoryMap(GstMemory* memory, GstMapFlags flags) : memory_(memory) {
    ok_ = memory_ && gst_memory_map(memory_, &map_, flags);
  }
  ~ScopedMemoryMap() {
    if (ok_)
      gst_memory_unmap(memory_, &map_);
  }
  ScopedMemoryMap(const ScopedMemoryMap&) = delete;
  ScopedMemoryMap& operator=(const ScopedMemoryMap&) = delete;

  bool ok() const { return ok_; }
  std::uint8_t* data() const { return ok_ ? map_.data : nullptr; }
  std::size_t size() const { return ok_ ? map_.size : 0; }
  std::span<std::uint8_t> bytes() const { return {data(), size()}; }

 private:
  GstMemory* memory_;
  GstMapInfo map_{};
  bool ok_ = false;
};

// Maps the first `size` bytes of `adapter` (size <= gst_adapter_available()).
class ScopedAdapterMap {
 public:
  ScopedAdapterMap(GstAdapter* adapter, std::size_t size) : adapter_(adapter), size_(size) {
    data_ = static_cast<const std::uint8_t*>(gst_adapter_map(adapter_, size_));
  }
  ~ScopedAdapterMap() {
    if (data_)
      gst_adapter_unmap(adapter_);
  }
  ScopedAdapterMap(const ScopedAdapterMap&) = delete;
  ScopedAdapterMap& operator=(const ScopedAdapterMap&) = delete;

  bool ok() const { return data_ != nullptr; }
  std::span<const std::uint8_t> bytes() const { return {data_, data_ ? size_ : 0}; }

 private:
  GstAdapter* adapter_;
  std::size_t size_;
  const std::uint8_t* data_ = nullptr;
};

}  // namespace ti::gst
