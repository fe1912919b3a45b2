// Mapped views of the project's raw buffers, checked against the stream's layout once, with one
// message naming what is wrong (docs/media-types.md):
// - RgbdBufferView: video/x-ti-rgbd, two memories (depth uint16 mm, colour RGB) as an RgbdFrame;
// - ClusterBufferView: video/x-ti-cluster, four tight memories (three GRAY8, one RGB);
// - ScopedVideoFrame: a GstVideoFrame mapped for the view's lifetime.
// Constructors throw core::Error; elements turn it into a STREAM FORMAT error.
// Thread-safety: as the mapped buffer; one view belongs to one thread.
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "core/rgbd_frame.h"
#include "gst/cluster_roles.h"
#include "gst/scoped_map.h"

namespace ti::gst {

class RgbdBufferView {
 public:
  // flags: GST_MAP_READ for an input, GST_MAP_WRITE for an output the element fills.
  RgbdBufferView(GstBuffer* buffer, int width, int height, GstMapFlags flags = GST_MAP_READ);
  RgbdBufferView(const RgbdBufferView&) = delete;
  RgbdBufferView& operator=(const RgbdBufferView&) = delete;

  // Shares the buffer's memory; the depth is copied only when its memory is not 2-byte aligned
  // (read views only: a write view's memory comes from an allocator, which aligns it).
  core::RgbdFrame& frame() { return frame_; }
  const core::RgbdFrame& frame() const { return frame_; }

 private:
  ScopedMemoryMap depth_, colour_;
  core::RgbdFrame frame_;
};

// Maps `buffer` into `view` for writing, for an element that fills an rgbd output; on failure
// posts the element error "Cannot map the output buffer: ..." on `element` and returns false.
bool map_rgbd_output(GstElement* element, GstBuffer* buffer, int width, int height,
                     std::optional<RgbdBufferView>& view);

class ClusterBufferView {
 public:
  ClusterBufferView(GstBuffer* buffer, int width, int height);
  // The layout check alone, without mapping: for an element that passes the memories on.
  static void check(GstBuffer* buffer, int width, int height);
  ClusterBufferView(const ClusterBufferView&) = delete;
  ClusterBufferView& operator=(const ClusterBufferView&) = delete;

  // The tight image of camera `role` (width x height x bytes_per_pixel(role)).
  std::span<const std::uint8_t> image(int role) const { return maps_[role]->bytes(); }

 private:
  std::array<std::unique_ptr<ScopedMemoryMap>, kRoles> maps_;
};

class ScopedVideoFrame {
 public:
  // Throws core::Error when the buffer cannot be mapped as `info` says.
  ScopedVideoFrame(const GstVideoInfo& info, GstBuffer* buffer, GstMapFlags flags);
  ~ScopedVideoFrame() { gst_video_frame_unmap(&frame_); }
  ScopedVideoFrame(const ScopedVideoFrame&) = delete;
  ScopedVideoFrame& operator=(const ScopedVideoFrame&) = delete;

  GstVideoFrame* get() { return &frame_; }
  std::uint8_t* plane(int i) const {
    return static_cast<std::uint8_t*>(GST_VIDEO_FRAME_PLANE_DATA(&frame_, i));
  }
  std::size_t stride(int i) const { return std::size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame_, i)); }
  int width() const { return GST_VIDEO_FRAME_WIDTH(&frame_); }
  int height() const { return GST_VIDEO_FRAME_HEIGHT(&frame_); }

 private:
  GstVideoFrame frame_;
};

}  // namespace ti::gst
