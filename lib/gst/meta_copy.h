// Copying a buffer's metadata to a buffer with other contents (the decoders, encoders and
// demuxers that make a new buffer per input buffer: tirgbdenc, tirgbddec, ticlusterdemux).
//
// Only metas whose API has no tags are copied: GStreamer's convention for metadata that does not
// depend on the buffer's layout (such as TiPoseMeta). Tagged metas (GstVideoMeta describes a
// plane layout, for example) would lie about the new buffer and are left behind.
// Thread-safety: as the buffers; `to` must be writable.
#pragma once

#include <gst/gst.h>

namespace ti::gst {

void copy_tagless_metas(GstBuffer* from, GstBuffer* to);

// The flags, the timestamps and the tagless metas.
void copy_frame_info(GstBuffer* from, GstBuffer* to);

}  // namespace ti::gst
