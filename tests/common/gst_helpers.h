// Small helpers shared by the element tests: buffer contents, the first error of a pipeline,
// per-process temporary paths.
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

// The text of an error message, which it takes (unrefs).
inline std::string error_text(GstMessage* m) {
  GError* e = nullptr;
  gst_message_parse_error(m, &e, nullptr);
  std::string text = e->message;
  g_error_free(e);
  gst_message_unref(m);
  return text;
}

// The text of the first error message waiting on `bus` ("" when there is none).
inline std::string bus_error(GstBus* bus) {
  GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  return m ? error_text(m) : std::string();
}

// A pipeline from a gst-launch description (the test fails when it does not parse).
inline GstElement* launch(const std::string& description) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(description.c_str(), &err);
  EXPECT_EQ(err, nullptr) << (err ? err->message : "");
  if (err)
    g_error_free(err);
  return p;
}

// The element called `name` in `bin` (transfer full).
inline GstElement* by_name(GstElement* bin, const char* name) {
  return gst_bin_get_by_name(GST_BIN(bin), name);
}

// Sets `launch` to PAUSED and returns the first error message on its bus ("" when none comes
// within 30 s).
inline std::string pipeline_error(const std::string& launch) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(launch.c_str(), &err);
  EXPECT_EQ(err, nullptr);
  if (err) {
    g_error_free(err);
    return "(launch failed)";
  }
  // Errors from negotiation are posted by the streaming thread, after the state change may
  // already have returned: wait for the message itself.
  gst_element_set_state(p, GST_STATE_PAUSED);
  GstBus* bus = gst_element_get_bus(p);
  std::string text;
  if (GstMessage* m = gst_bus_timed_pop_filtered(bus, 30 * GST_SECOND, GST_MESSAGE_ERROR))
    text = error_text(m);
  gst_object_unref(bus);
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  return text;
}

// A path in the temporary directory unique to this process.
inline std::filesystem::path temp_path(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("ti-test-") + std::to_string(::getpid()) + "-" + name);
}

}  // namespace ti::test
