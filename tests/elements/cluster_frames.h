// Test images for the cluster elements: recognisable pixels per camera and frame, raw video
// buffers in GStreamer's default layout (padded rows), and reading a raw frame back tightly.
#pragma once

#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/gst_helpers.h"
#include "core/rig.h"
#include "io/rig_file.h"
#include "studio/studio_rig.h"

namespace ti::test {

inline constexpr const char* kRoleSuffix[4] = {"ref", "second", "third", "colour"};

inline int bytes_per_pixel(int role) {
  return role == 3 ? 3 : 1;
}

// Tightly packed pixels of camera `role` in frame `frame`: every byte depends on both.
inline std::vector<std::uint8_t> image(int role, int width, int height, int frame) {
  const int row = bytes_per_pixel(role) * width;
  std::vector<std::uint8_t> v(std::size_t(row) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < row; ++x)
      v[std::size_t(y) * row + x] = std::uint8_t(x * 7 + y * 3 + frame * 29 + role * 61);
  return v;
}

inline std::string raw_caps(int role, int width, int height, int fps_n = 15, int fps_d = 1) {
  return "video/x-raw,format=" + std::string(role == 3 ? "RGB" : "GRAY8") +
         ",width=" + std::to_string(width) + ",height=" + std::to_string(height) +
         ",framerate=" + std::to_string(fps_n) + "/" + std::to_string(fps_d);
}

// A video/x-raw buffer of `pixels` with GStreamer's default strides; padding bytes are 0xEE so
// that a reader which ignores the stride is caught.
inline GstBuffer* raw_buffer(int role, int width, int height,
                             const std::vector<std::uint8_t>& pixels, GstClockTime pts,
                             GstClockTime duration) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, role == 3 ? GST_VIDEO_FORMAT_RGB : GST_VIDEO_FORMAT_GRAY8, width,
                            height);
  const std::size_t stride = GST_VIDEO_INFO_PLANE_STRIDE(&info, 0);
  const std::size_t row = std::size_t(bytes_per_pixel(role)) * width;
  std::vector<std::uint8_t> bytes(GST_VIDEO_INFO_SIZE(&info), 0xEE);
  for (int y = 0; y < height; ++y)
    std::copy_n(pixels.begin() + std::ptrdiff_t(y * row), row,
                bytes.begin() + std::ptrdiff_t(y * stride));
  GstBuffer* b = gst_buffer_new_memdup(bytes.data(), bytes.size());
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = duration;
  return b;
}

// The pixels of a raw video buffer, tightly packed, read as `caps` (and a GstVideoMeta) say.
inline std::vector<std::uint8_t> tight_pixels(GstBuffer* buffer, GstCaps* caps) {
  GstVideoInfo info;
  EXPECT_TRUE(gst_video_info_from_caps(&info, caps));
  GstVideoFrame frame;
  if (!gst_video_frame_map(&frame, &info, buffer, GST_MAP_READ)) {
    ADD_FAILURE() << "cannot map the frame";
    return {};
  }
  const int row = GST_VIDEO_FRAME_COMP_PSTRIDE(&frame, 0) * GST_VIDEO_FRAME_WIDTH(&frame);
  const int stride = GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0);
  const auto* data = static_cast<const std::uint8_t*>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0));
  std::vector<std::uint8_t> v;
  for (int y = 0; y < GST_VIDEO_FRAME_HEIGHT(&frame); ++y)
    v.insert(v.end(), data + std::size_t(y) * stride, data + std::size_t(y) * stride + row);
  gst_video_frame_unmap(&frame);
  return v;
}

// The studio's rig at this size, written to `path`.
inline core::Rig write_rig(const std::filesystem::path& path, int width, int height) {
  core::Rig rig = studio::make_studio_rig({.width = width, .height = height});
  io::save_rig(rig, path);
  return rig;
}

}  // namespace ti::test
