// The C++ side of the Python example's test (receive_example.sh): decodes a recording of the
// skeleton stream (gdppay of application/x-ti-skel) with tiskeldec and prints, for every cloud,
// the line docs/examples/receive.py prints for it (its frame number, point count and the CRC-32s
// of its xyz float32 and rgb bytes), read with the project's own reader (cloud_from_buffer).
// Usage: cloud_digest RECORDING.gdp
#include <gst/app/gstappsink.h>
#include <gst/gst.h>
#include <zlib.h>

#include <cstdio>
#include <string>

#include "gst/cloud_buffer.h"

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  if (argc != 2) {
    std::fprintf(stderr, "usage: cloud_digest RECORDING.gdp\n");
    return 2;
  }
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(
      "filesrc name=src ! gdpdepay ! tiskeldec ! appsink name=clouds sync=false", &err);
  if (!p) {
    std::fprintf(stderr, "cloud_digest: %s\n", err->message);
    return 1;
  }
  GstElement* src = gst_bin_get_by_name(GST_BIN(p), "src");
  g_object_set(src, "location", argv[1], nullptr);
  gst_object_unref(src);
  GstElement* sink = gst_bin_get_by_name(GST_BIN(p), "clouds");
  gst_element_set_state(p, GST_STATE_PLAYING);
  int clouds = 0;
  while (GstSample* sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 30 * GST_SECOND)) {
    GstBuffer* b = gst_sample_get_buffer(sample);
    const ti::core::PointCloud cloud = ti::gst::cloud_from_buffer(b);
    const auto xyz = cloud.xyz();
    const auto rgb = cloud.rgb();
    const uLong xyz_crc =
        crc32(0, reinterpret_cast<const Bytef*>(xyz.data()), uInt(xyz.size() * sizeof(float)));
    const uLong rgb_crc = crc32(0, rgb.data(), uInt(rgb.size()));
    std::printf("cloud frame=%llu points=%zu xyz-crc=%08lx rgb-crc=%08lx\n",
                (unsigned long long)GST_BUFFER_OFFSET(b), cloud.size(), xyz_crc, rgb_crc);
    gst_sample_unref(sample);
    ++clouds;
  }
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(p);
  if (clouds == 0) {
    std::fprintf(stderr, "cloud_digest: no cloud decoded from %s\n", argv[1]);
    return 1;
  }
  return 0;
}
