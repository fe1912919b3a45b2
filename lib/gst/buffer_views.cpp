#include "gst/buffer_views.h"

#include <cstring>
#include <exception>
#include <string>

#include "core/error.h"

namespace ti::gst {
namespace {

GstMemory* memory_or_null(GstBuffer* buffer, guint n, guint index) {
  return gst_buffer_n_memory(buffer) == n ? gst_buffer_peek_memory(buffer, index) : nullptr;
}

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

RgbdBufferView::RgbdBufferView(GstBuffer* buffer, int width, int height, GstMapFlags flags)
    : depth_(memory_or_null(buffer, 2, 0), flags), colour_(memory_or_null(buffer, 2, 1), flags) {
  const std::size_t pixels = std::size_t(width) * std::size_t(height);
  if (gst_buffer_n_memory(buffer) != 2 || !depth_.ok() || !colour_.ok() ||
      depth_.size() != 2 * pixels || colour_.size() != 3 * pixels)
    throw core::Error("a video/x-ti-rgbd buffer of " + size_text(width, height) +
                      " needs two memories of " + std::to_string(2 * pixels) + " and " +
                      std::to_string(3 * pixels) + " bytes (depth, colour); this one has " +
                      std::to_string(gst_buffer_n_memory(buffer)) + " memories of " +
                      std::to_string(gst_buffer_get_size(buffer)) + " bytes in all");
  frame_.depth_mm = cv::Mat(height, width, CV_16UC1, depth_.data());
  if (reinterpret_cast<std::uintptr_t>(depth_.data()) % alignof(std::uint16_t) != 0) {
    if (flags & GST_MAP_WRITE)
      throw core::Error("a video/x-ti-rgbd output buffer whose depth memory is not aligned");
    cv::Mat aligned(height, width, CV_16UC1);
    std::memcpy(aligned.data, depth_.data(), 2 * pixels);
    frame_.depth_mm = aligned;
  }
  frame_.colour = cv::Mat(height, width, CV_8UC3, colour_.data());
}

void ClusterBufferView::check(GstBuffer* buffer, int width, int height) {
  const guint n = gst_buffer_n_memory(buffer);
  if (n != guint(kRoles))
    throw core::Error("Malformed cluster buffer: " + std::to_string(n) +
                      " memory blocks, expected 4 (reference, second, third, colour)");
  for (int r = 0; r < kRoles; ++r) {
    const std::size_t size =
        gst_memory_get_sizes(gst_buffer_peek_memory(buffer, r), nullptr, nullptr);
    const std::size_t want = std::size_t(bytes_per_pixel(r)) * width * height;
    if (size != want)
      throw core::Error("Malformed cluster buffer: memory " + std::to_string(r) + " (" +
                        role_text(r) + ") has " + std::to_string(size) + " bytes, expected " +
                        std::to_string(want) + " for " + size_text(width, height) + " " +
                        raw_format_name(r));
  }
}

ClusterBufferView::ClusterBufferView(GstBuffer* buffer, int width, int height) {
  check(buffer, width, height);
  for (int r = 0; r < kRoles; ++r) {
    maps_[r] = std::make_unique<ScopedMemoryMap>(gst_buffer_peek_memory(buffer, r), GST_MAP_READ);
    if (!maps_[r]->ok())
      throw core::Error("cannot read memory " + std::to_string(r) + " (" + role_text(r) +
                        ") of a cluster buffer");
  }
}

ScopedVideoFrame::ScopedVideoFrame(const GstVideoInfo& info, GstBuffer* buffer, GstMapFlags flags) {
  if (!gst_video_frame_map(&frame_, const_cast<GstVideoInfo*>(&info), buffer, flags))
    throw core::Error(
        std::string("cannot map a ") + gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(&info)) +
        " frame of " + size_text(GST_VIDEO_INFO_WIDTH(&info), GST_VIDEO_INFO_HEIGHT(&info)) +
        " from a buffer of " + std::to_string(gst_buffer_get_size(buffer)) + " bytes");
}

bool map_rgbd_output(GstElement* element, GstBuffer* buffer, int width, int height,
                     std::optional<RgbdBufferView>& view) {
  try {
    view.emplace(buffer, width, height, GST_MAP_WRITE);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(element, CORE, FAILED, ("Cannot map the output buffer: %s", e.what()),
                      (nullptr));
    return false;
  }
  return true;
}

}  // namespace ti::gst
