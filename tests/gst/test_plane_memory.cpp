// packed_plane_memory (lib/gst/plane_memory.h): a video frame's plane without row padding, the
// buffer's own memory when its rows are already tight.
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"
#include "gst/plane_memory.h"

namespace {

GstVideoInfo video_info(GstVideoFormat format, int width, int height) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, format, width, height);
  return info;
}

// A buffer holding `bytes`, with a video meta when `stride` is not 0 (the frame at `offset`).
GstBuffer* frame_buffer(const std::vector<std::uint8_t>& bytes, const GstVideoInfo& info,
                        int stride = 0, gsize offset = 0) {
  GstBuffer* b = gst_buffer_new_allocate(nullptr, bytes.size(), nullptr);
  gst_buffer_fill(b, 0, bytes.data(), bytes.size());
  if (stride) {
    gsize offsets[GST_VIDEO_MAX_PLANES] = {offset};
    gint strides[GST_VIDEO_MAX_PLANES] = {stride};
    gst_buffer_add_video_meta_full(b, GST_VIDEO_FRAME_FLAG_NONE, GST_VIDEO_INFO_FORMAT(&info),
                                   GST_VIDEO_INFO_WIDTH(&info), GST_VIDEO_INFO_HEIGHT(&info), 1,
                                   offsets, strides);
  }
  return b;
}

std::vector<std::uint8_t> bytes_of(GstMemory* mem) {
  GstMapInfo map;
  if (!gst_memory_map(mem, &map, GST_MAP_READ))
    return {};
  std::vector<std::uint8_t> v(map.data, map.data + map.size);
  gst_memory_unmap(mem, &map);
  return v;
}

// Whether `mem` reads the bytes of `buffer` from `offset` on (shared, not copied).
bool shares(GstMemory* mem, GstBuffer* buffer, gsize offset) {
  GstMapInfo a, b;
  if (!gst_buffer_map(buffer, &a, GST_MAP_READ))
    return false;
  const bool mapped = gst_memory_map(mem, &b, GST_MAP_READ);
  const bool same = mapped && b.data == a.data + offset;
  if (mapped)
    gst_memory_unmap(mem, &b);
  gst_buffer_unmap(buffer, &a);
  return same;
}

// What packed_plane_memory makes of `buffer` (taken): the memory's bytes, and whether it reads
// them from the buffer's own memory at `offset`.
struct Packed {
  std::vector<std::uint8_t> bytes;
  bool shared = false;
};
Packed packed(const GstVideoInfo& info, GstBuffer* buffer, gsize offset = 0) {
  Packed p;
  if (GstMemory* mem = ti::gst::packed_plane_memory(info, buffer)) {
    p = {bytes_of(mem), shares(mem, buffer, offset)};
    gst_memory_unref(mem);
  }
  gst_buffer_unref(buffer);
  return p;
}

}  // namespace

TEST(PackedPlaneMemory, TightRowsAreSharedFromTheFramesOffset) {
  const GstVideoInfo info = video_info(GST_VIDEO_FORMAT_GRAY8, 4, 2);
  const Packed tight = packed(info, frame_buffer({1, 2, 3, 4, 5, 6, 7, 8}, info));
  EXPECT_TRUE(tight.shared);
  EXPECT_EQ(tight.bytes, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  // The frame 3 bytes into its buffer (a video meta says where): that part is shared.
  const Packed inside =
      packed(info, frame_buffer({9, 9, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9}, info, 4, 3), 3);
  EXPECT_TRUE(inside.shared);
  EXPECT_EQ(inside.bytes, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(PackedPlaneMemory, PaddedRowsAreRepacked) {
  // GRAY8 3 wide: GStreamer's rows are 4 bytes apart.
  const GstVideoInfo gray = video_info(GST_VIDEO_FORMAT_GRAY8, 3, 2);
  const Packed padded = packed(gray, frame_buffer({1, 2, 3, 0, 4, 5, 6, 0}, gray));
  EXPECT_FALSE(padded.shared);
  EXPECT_EQ(padded.bytes, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6}));
  // RGB 2 wide, rows 8 bytes apart: 6 bytes of each kept.
  const GstVideoInfo rgb = video_info(GST_VIDEO_FORMAT_RGB, 2, 2);
  const Packed rgb_padded =
      packed(rgb, frame_buffer({1, 2, 3, 4, 5, 6, 0, 0, 7, 8, 9, 10, 11, 12, 0, 0}, rgb));
  EXPECT_FALSE(rgb_padded.shared);
  EXPECT_EQ(rgb_padded.bytes, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}));
}

TEST(PackedPlaneMemory, ABufferTooSmallForTheFrameIsAnError) {
  const GstVideoInfo info = video_info(GST_VIDEO_FORMAT_GRAY8, 4, 2);
  GstBuffer* small = frame_buffer({1, 2, 3, 4}, info);
  std::string message;
  try {
    GstMemory* mem = ti::gst::packed_plane_memory(info, small);
    if (mem)
      gst_memory_unref(mem);
  } catch (const ti::core::Error& e) {
    message = e.what();
  }
  EXPECT_EQ(message, "cannot map a GRAY8 frame of 4x2 from a buffer of 4 bytes");
  gst_buffer_unref(small);
}
