/**
 * SECTION:element-tirgbdview
 * @title: tirgbdview
 *
 * Makes a `video/x-ti-rgbd` stream (depth + registered colour of one cluster) viewable as plain
 * RGB video.
 *
 * It shows the depth through a colour map (red near, blue far, black where there is no depth,
 * scaled between #tirgbdview:near and #tirgbdview:far), the registered colour, or both side by
 * side (#tirgbdview:mode).
 *
 * ## Example launch lines
 *
 * Titrinocular's depth of the studio beside the registered colour, on screen:
 * |[
 * gst-launch-1.0 tistudiosrc empty-frames=10 num-buffers=40 ! titrinocular ! tirgbdview ! \
 *     videoconvert ! autovideosink
 * ]|
 *
 * The studio's true depth of one frame as a PNG picture:
 * |[
 * gst-launch-1.0 tistudiosrc output=rgbd num-buffers=1 ! tirgbdview mode=depth ! pngenc ! \
 *     filesink location=true-depth.png
 * ]|
 *
 * See also: #titrinocular, #tirgbddec, #tistudiosrc
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <exception>
#include <optional>

#include "element_class.h"
#include "elements.h"
#include "gst/buffer_views.h"
#include "gst/caps.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
#include "stereo/depth_view.h"
#include "ti-enums.h"
#include "titrinocularenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_rgbd_view_debug);
#define GST_CAT_DEFAULT ti_rgbd_view_debug

#define TI_TYPE_RGBD_VIEW (ti_rgbd_view_get_type())
G_DECLARE_FINAL_TYPE(TiRgbdView, ti_rgbd_view, TI, RGBD_VIEW, GstBaseTransform)

namespace {

constexpr TiDepthViewMode kDefaultMode = TI_DEPTH_VIEW_SIDE_BY_SIDE;
const ti::stereo::DepthViewOptions kDefaults{};

struct Settings {
  TiDepthViewMode mode = kDefaultMode;
  double near_m = kDefaults.near_m, far_m = kDefaults.far_m;
};

ti::stereo::DepthViewMode to_mode(TiDepthViewMode m) {
  switch (m) {
    case TI_DEPTH_VIEW_DEPTH:
      return ti::stereo::DepthViewMode::kDepth;
    case TI_DEPTH_VIEW_COLOUR:
      return ti::stereo::DepthViewMode::kColour;
    case TI_DEPTH_VIEW_SIDE_BY_SIDE:
    default:
      return ti::stereo::DepthViewMode::kSideBySide;
  }
}

struct State {
  int width = 0, height = 0;  // of the rgbd frames
  GstVideoInfo out_info;
  ti::stereo::DepthViewMode mode = ti::stereo::DepthViewMode::kSideBySide;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiRgbdView {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRgbdView, ti_rgbd_view, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tirgbdview, "tirgbdview", GST_RANK_NONE, TI_TYPE_RGBD_VIEW)

static GstCaps* ti_rgbd_view_transform_caps(GstBaseTransform* trans, GstPadDirection direction,
                                            GstCaps* caps, GstCaps* filter) {
  TiRgbdView* self = TI_RGBD_VIEW(trans);
  const ti::stereo::DepthViewMode mode =
      ti::gst::with_lock(self, [&] { return to_mode(self->impl->settings.mode); });
  const int factor = ti::stereo::depth_view_width(1, mode);
  GstCaps* out = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    const GstStructure* in = gst_caps_get_structure(caps, i);
    GstStructure* s = direction == GST_PAD_SINK
                          ? ti::gst::StructureBuilder("video/x-raw").set("format", "RGB").take()
                          : gst_structure_new_empty(ti::gst::kRgbdMediaType);
    for (const char* field : {"height", "framerate"})
      if (const GValue* v = gst_structure_get_value(in, field))
        gst_structure_set_value(s, field, v);
    int w = 0;
    if (gst_structure_get_int(in, "width", &w)) {
      if (direction == GST_PAD_SINK)
        ti::gst::Fields(s).set("width", gint(w * factor));
      else if (w % factor == 0)
        ti::gst::Fields(s).set("width", gint(w / factor));
      else {
        gst_structure_free(s);
        continue;
      }
    } else {
      gst_structure_set(s, "width", GST_TYPE_INT_RANGE, 1, 65535, nullptr);
    }
    gst_caps_append_structure(out, s);
  }
  return ti::gst::filtered(out, filter);
}

static gboolean ti_rgbd_view_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps* outcaps) {
  TiRgbdView* self = TI_RGBD_VIEW(trans);
  State st;
  const GstStructure* s = gst_caps_get_structure(incaps, 0);
  if (!gst_structure_get_int(s, "width", &st.width) ||
      !gst_structure_get_int(s, "height", &st.height) ||
      !gst_video_info_from_caps(&st.out_info, outcaps)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Cannot use caps %" GST_PTR_FORMAT, incaps),
                      (nullptr));
    return FALSE;
  }
  {
    const ti::gst::ObjectLock lock(self);
    st.mode = to_mode(self->impl->settings.mode);
  }
  self->impl->state = st;
  return TRUE;
}

static gboolean ti_rgbd_view_transform_size(GstBaseTransform*, GstPadDirection direction, GstCaps*,
                                            gsize, GstCaps* othercaps, gsize* othersize) {
  // One picture per frame, whatever the input size: the size of the video frame.
  GstVideoInfo info;
  if (direction != GST_PAD_SINK || !gst_video_info_from_caps(&info, othercaps))
    return FALSE;
  *othersize = GST_VIDEO_INFO_SIZE(&info);
  return TRUE;
}

static GstFlowReturn ti_rgbd_view_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                            GstBuffer* outbuf) {
  TiRgbdView* self = TI_RGBD_VIEW(trans);
  if (!self->impl->state) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const State& st = *self->impl->state;
  ti::stereo::DepthViewOptions options;
  options.mode = st.mode;
  {
    const ti::gst::ObjectLock lock(self);
    options.near_m = self->impl->settings.near_m;
    options.far_m = self->impl->settings.far_m;
  }
  std::optional<ti::gst::RgbdBufferView> in;
  try {
    in.emplace(inbuf, st.width, st.height);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("%s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  try {
    ti::gst::ScopedVideoFrame frame(st.out_info, outbuf, GST_MAP_WRITE);
    cv::Mat out(st.height, frame.width(), CV_8UC3, frame.plane(0), frame.stride(0));
    ti::stereo::draw_depth_view(in->frame(), options, out);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Cannot draw the depth view: %s", e.what()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  return GST_FLOW_OK;
}

static void ti_rgbd_view_class_init(TiRgbdViewClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiRgbdView, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiRgbdView, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRgbdView, &ti_rgbd_view_parent_class>;
  trans_class->transform_caps = ti_rgbd_view_transform_caps;
  trans_class->set_caps = ti_rgbd_view_set_caps;
  trans_class->transform_size = ti_rgbd_view_transform_size;
  trans_class->transform = ti_rgbd_view_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto ready_only = ti::plugin::kReadyOnly;
  const auto playing = ti::plugin::kPlaying;
  properties.add(gobject_class,
                 g_param_spec_enum("mode", "Mode",
                                   "depth: the depth colour-mapped; colour: the registered colour; "
                                   "side-by-side: both, twice as wide",
                                   TI_TYPE_DEPTH_VIEW_MODE, kDefaultMode, ready_only),
                 &Settings::mode);
  properties.add(gobject_class,
                 g_param_spec_double("near", "Near", "Depth drawn red, metres", 0.0, 1000.0,
                                     kDefaults.near_m, playing),
                 &Settings::near_m);
  properties.add(gobject_class,
                 g_param_spec_double("far", "Far", "Depth drawn blue, metres (more than near)",
                                     0.001, 10000.0, kDefaults.far_m, playing),
                 &Settings::far_m);

  ti::plugin::add_sink_and_src(element_class, ti::gst::kRgbdTemplateCaps,
                               "video/x-raw, format=(string)RGB, width=(int)[1, 131070], "
                               "height=(int)[1, 65535], framerate=(fraction)[0/1, 2147483647/1]");
  ti::plugin::set_metadata(element_class, "Depth view", "Filter/Converter/Video",
                           "Draws depth and registered colour as RGB video");
  gst_type_mark_as_plugin_api(TI_TYPE_DEPTH_VIEW_MODE, (GstPluginAPIFlags)0);
  GST_DEBUG_CATEGORY_INIT(ti_rgbd_view_debug, "tirgbdview", 0, "depth view");
}

static void ti_rgbd_view_init(TiRgbdView* self) {
  self->impl = new Impl();
}
