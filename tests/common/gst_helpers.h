// Small helpers shared by the element tests: buffer contents and per-process temporary paths
// (harnesses, pipelines and their messages: common/element_harness.h).
#pragma once

#include <gst/gst.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ti::test {

inline std::vector<std::uint8_t> memory_bytes(GstBuffer* b, guint i) {
  GstMemory* m = gst_buffer_peek_memory(b, i);
  GstMapInfo map;
  if (!gst_memory_map(m, &map, GST_MAP_READ)) {
    ADD_FAILURE() << "cannot map memory " << i;
    return {};
  }
  std::vector<std::uint8_t> v(map.data, map.data + map.size);
  gst_memory_unmap(m, &map);
  return v;
}

inline std::vector<std::uint8_t> buffer_bytes(GstBuffer* b) {
  std::vector<std::uint8_t> v(gst_buffer_get_size(b));
  gst_buffer_extract(b, 0, v.data(), v.size());
  return v;
}

// A path in the temporary directory unique to this process.
inline std::filesystem::path temp_path(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("ti-test-") + std::to_string(::getpid()) + "-" + name);
}

}  // namespace ti::test
