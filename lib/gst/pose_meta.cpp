#include "pose_meta.h"

namespace ti::gst {

namespace {

struct TiPoseMeta {
  GstMeta meta;
  PoseSample* sample;  // owned
};

gboolean pose_meta_init(GstMeta* meta, gpointer, GstBuffer*) {
  reinterpret_cast<TiPoseMeta*>(meta)->sample = nullptr;
  return TRUE;
}

void pose_meta_free(GstMeta* meta, GstBuffer*) {
  auto* m = reinterpret_cast<TiPoseMeta*>(meta);
  delete m->sample;
  m->sample = nullptr;
}

gboolean pose_meta_transform(GstBuffer* dest, GstMeta* meta, GstBuffer*, GQuark type, gpointer) {
  auto* m = reinterpret_cast<TiPoseMeta*>(meta);
  if (!GST_META_TRANSFORM_IS_COPY(type) || !m->sample)
    return FALSE;
  add_pose_meta(dest, *m->sample);
  return TRUE;
}

}  // namespace

GType pose_meta_api_get_type() {
  static GType type = 0;
  static const gchar* tags[] = {nullptr};
  if (g_once_init_enter(&type)) {
    // The plugin and a program that uses it may each link this library: register once per
    // process, and let a second copy find the first one's registration.
    GType t = g_type_from_name("TiPoseMetaAPI");
    if (!t)
      t = gst_meta_api_type_register("TiPoseMetaAPI", tags);
    g_once_init_leave(&type, t);
  }
  return type;
}

const GstMetaInfo* pose_meta_get_info() {
  static const GstMetaInfo* info = nullptr;
  if (g_once_init_enter(&info)) {
    const GstMetaInfo* i = gst_meta_get_info("TiPoseMeta");
    if (!i)
      i = gst_meta_register(pose_meta_api_get_type(), "TiPoseMeta", sizeof(TiPoseMeta),
                            pose_meta_init, pose_meta_free, pose_meta_transform);
    g_once_init_leave(&info, i);
  }
  return info;
}

void add_pose_meta(GstBuffer* buffer, PoseSample sample) {
  auto* m =
      reinterpret_cast<TiPoseMeta*>(gst_buffer_add_meta(buffer, pose_meta_get_info(), nullptr));
  if (m)
    m->sample = new PoseSample(std::move(sample));
}

const PoseSample* get_pose_meta(GstBuffer* buffer) {
  auto* m = reinterpret_cast<TiPoseMeta*>(gst_buffer_get_meta(buffer, pose_meta_api_get_type()));
  return m ? m->sample : nullptr;
}

}  // namespace ti::gst
