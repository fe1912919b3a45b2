#include "cloud_buffer.h"

#include <string>

#include "core/error.h"

namespace ti::gst {

GstBuffer* cloud_to_buffer(const core::PointCloud& cloud) {
  if (cloud.size() > kCloudMaxPoints)
    throw core::Error("cloud: " + std::to_string(cloud.size()) +
                      " points is more than a buffer can hold");
  const std::size_t size = cloud_layout_bytes(cloud.size(), cloud.has_cluster());
  GstBuffer* buffer = gst_buffer_new_allocate(nullptr, size, nullptr);
  if (!buffer)
    throw core::Error("cannot allocate a cloud buffer of " + std::to_string(size) + " bytes");
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buffer);
    throw core::Error("cannot map a new cloud buffer");
  }
  try {
    write_cloud_layout(cloud, {map.data, map.size});
  } catch (...) {
    gst_buffer_unmap(buffer, &map);
    gst_buffer_unref(buffer);
    throw;
  }
  gst_buffer_unmap(buffer, &map);
  return buffer;
}

MappedCloud::MappedCloud(GstBuffer* buffer) : map_(buffer) {
  if (!map_.ok())
    throw core::Error("cannot map the cloud buffer");
  std::string error;
  const auto view = parse_cloud_layout(map_.bytes(), &error);
  if (!view)
    throw core::Error(error);
  view_ = *view;
}

core::PointCloud cloud_from_buffer(GstBuffer* buffer) {
  return MappedCloud(buffer).view().to_cloud();
}

}  // namespace ti::gst
