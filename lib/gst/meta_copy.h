// Copying a buffer's metadata to a buffer with other contents.
//
// Only metas whose API has no tags are copied: GStreamer's convention for metadata that does not
// depend on the buffer's layout (such as TiPoseMeta). Tagged metas (GstVideoMeta describes a
// plane layout, for example) would lie about the new buffer and are left behind.
// Thread-safety: as the buffers; `to` must be writable.
#pragma once

#include <gst/gst.h>

namespace ti::gst {

void copy_tagless_metas(GstBuffer* from, GstBuffer* to);

}  // namespace ti::gst
