#include "meta_copy.h"

namespace ti::gst {

namespace {

gboolean copy_one(GstBuffer* from, GstMeta** meta, gpointer user_data) {
  const GstMetaInfo* info = (*meta)->info;
  const gchar* const* tags = gst_meta_api_type_get_tags(info->api);
  if ((tags == nullptr || tags[0] == nullptr) && info->transform_func) {
    GstMetaTransformCopy copy = {FALSE, 0, static_cast<gsize>(-1)};
    info->transform_func(static_cast<GstBuffer*>(user_data), *meta, from, _gst_meta_transform_copy,
                         &copy);
  }
  return TRUE;
}

}  // namespace

void copy_tagless_metas(GstBuffer* from, GstBuffer* to) {
  gst_buffer_foreach_meta(from, copy_one, to);
}

void copy_frame_info(GstBuffer* from, GstBuffer* to) {
  gst_buffer_copy_into(to, from,
                       GstBufferCopyFlags(GST_BUFFER_COPY_FLAGS | GST_BUFFER_COPY_TIMESTAMPS), 0,
                       static_cast<gsize>(-1));
  copy_tagless_metas(from, to);
}

}  // namespace ti::gst
