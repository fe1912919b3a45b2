#include "skeleton_meta.h"

namespace ti::gst {

namespace {

struct TiSkeletonMeta {
  GstMeta meta;
  SkeletonFit* fit;  // owned
};

gboolean skeleton_meta_init(GstMeta* meta, gpointer, GstBuffer*) {
  reinterpret_cast<TiSkeletonMeta*>(meta)->fit = nullptr;
  return TRUE;
}

void skeleton_meta_free(GstMeta* meta, GstBuffer*) {
  auto* m = reinterpret_cast<TiSkeletonMeta*>(meta);
  delete m->fit;
  m->fit = nullptr;
}

gboolean skeleton_meta_transform(GstBuffer* dest, GstMeta* meta, GstBuffer*, GQuark type,
                                 gpointer data) {
  auto* m = reinterpret_cast<TiSkeletonMeta*>(meta);
  if (!GST_META_TRANSFORM_IS_COPY(type) || !m->fit)
    return FALSE;
  SkeletonFit copy = *m->fit;
  // A copy of part of the buffer no longer has the same points.
  const auto* copy_data = static_cast<const GstMetaTransformCopy*>(data);
  if (copy_data && copy_data->region)
    copy.labels.reset();
  add_skeleton_meta(dest, std::move(copy));
  return TRUE;
}

}  // namespace

GType skeleton_meta_api_get_type() {
  static GType type = 0;
  static const gchar* tags[] = {nullptr};
  if (g_once_init_enter(&type)) {
    GType t = g_type_from_name("TiSkeletonMetaAPI");
    if (!t)
      t = gst_meta_api_type_register("TiSkeletonMetaAPI", tags);
    g_once_init_leave(&type, t);
  }
  return type;
}

const GstMetaInfo* skeleton_meta_get_info() {
  static const GstMetaInfo* info = nullptr;
  if (g_once_init_enter(&info)) {
    const GstMetaInfo* i = gst_meta_get_info("TiSkeletonMeta");
    if (!i)
      i = gst_meta_register(skeleton_meta_api_get_type(), "TiSkeletonMeta", sizeof(TiSkeletonMeta),
                            skeleton_meta_init, skeleton_meta_free, skeleton_meta_transform);
    g_once_init_leave(&info, i);
  }
  return info;
}

void add_skeleton_meta(GstBuffer* buffer, SkeletonFit fit) {
  auto* m = reinterpret_cast<TiSkeletonMeta*>(
      gst_buffer_add_meta(buffer, skeleton_meta_get_info(), nullptr));
  if (m)
    m->fit = new SkeletonFit(std::move(fit));
}

const SkeletonFit* get_skeleton_meta(GstBuffer* buffer) {
  auto* m =
      reinterpret_cast<TiSkeletonMeta*>(gst_buffer_get_meta(buffer, skeleton_meta_api_get_type()));
  return m ? m->fit : nullptr;
}

}  // namespace ti::gst
