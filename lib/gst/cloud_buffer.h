// application/x-ti-cloud buffers: a PointCloud into a GstBuffer and back (layout: cloud_layout.h).
// Thread-safety: free functions and a scoped mapping object; no shared state.
#pragma once

#include <gst/gst.h>

#include "cloud_layout.h"
#include "core/point_cloud.h"
#include "scoped_map.h"

namespace ti::gst {

// A new buffer (one memory block) holding `cloud`. Throws core::Error when it cannot.
GstBuffer* cloud_to_buffer(const core::PointCloud& cloud);

// Maps `buffer` for reading and validates it; throws core::Error naming the problem.
class MappedCloud {
 public:
  explicit MappedCloud(GstBuffer* buffer);
  MappedCloud(const MappedCloud&) = delete;
  MappedCloud& operator=(const MappedCloud&) = delete;

  const CloudView& view() const { return view_; }

 private:
  ScopedBufferMap map_;
  CloudView view_;
};

// Copies a buffer's cloud out. Throws core::Error on an invalid buffer.
core::PointCloud cloud_from_buffer(GstBuffer* buffer);

}  // namespace ti::gst
