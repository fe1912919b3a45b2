/**
 * SECTION:element-tirender
 * @title: tirender
 *
 * Renders point clouds (application/x-ti-cloud) as video, the way a remote site shows the
 * performer.
 *
 * Every point is splatted with a z-buffer (lib/render/splat_renderer.h, docs/rendering.md), seen
 * by a virtual camera that orbits #tirender:target at #tirender:distance, #tirender:azimuth and
 * #tirender:elevation, with a vertical field of view #tirender:fov. The splat's size follows the
 * cloud's point spacing (#tirender:point-size, or estimated per frame) and the distance.
 *
 * #tirender:orbit turns the camera by that many degrees per second of stream time (the buffer's
 * PTS) for a slow turn around the performer. #tirender:tiled draws the six views 60 degrees
 * apart that the rendered-PSNR measure uses, in 3 columns and 2 rows. #tirender:show-skeleton
 * draws the skeleton tiskeltrack fitted (green), #tirender:show-truth the studio's true pose
 * (yellow), when the buffers carry them.
 *
 * The output is RGB, RGBA or BGRx at #tirender:width x #tirender:height, with the input's frame
 * rate (0/1 when the input has none). In RGBA, pixels that no point and no overlay covers have
 * alpha 0 (and the background colour), covered ones 255, for compositing.
 *
 * ## Example launch lines
 *
 * PLY clouds on screen, the camera turning 20 degrees a second around the performer:
 * |[
 * gst-launch-1.0 multifilesrc location=cloud-%05d.ply caps=application/x-ply ! tiplydec ! \
 *     tirender orbit=20 ! videoconvert ! autovideosink
 * ]|
 *
 * The six views of the quality measure of one PLY file, into one PNG picture:
 * |[
 * gst-launch-1.0 filesrc location=cloud.ply ! tiplydec ! \
 *     tirender tiled=true width=960 height=480 ! videoconvert ! pngenc ! \
 *     filesink location=six-views.png
 * ]|
 *
 * See also: #ticompare, #tiskeldec, #tiskeltrack, #tiplydec
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <cmath>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "core/cpu_time.h"
#include "core/error.h"
#include "element_class.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/pose_meta.h"
#include "gst/skeleton_meta.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
#include "render/splat_renderer.h"

GST_DEBUG_CATEGORY_STATIC(ti_render_debug);
#define GST_CAT_DEFAULT ti_render_debug

#define TI_TYPE_RENDER (ti_render_get_type())
G_DECLARE_FINAL_TYPE(TiRender, ti_render, TI, RENDER, GstBaseTransform)

namespace {

const ti::render::ViewCamera kCamera{};
const ti::render::RenderSettings kRender{};
constexpr const char* kDefaultTarget = "0,0.9,0";

struct Settings {
  int width = kRender.width, height = kRender.height;
  ti::render::ViewCamera camera = kCamera;
  std::string target = kDefaultTarget;
  guint background = 0x000000;
  double orbit_deg_s = 0;
  bool tiled = false;
  double point_size_m = kRender.point_spacing_m, splat_scale = kRender.splat_scale;
  bool show_skeleton = false, show_truth = false;
};

struct Stats {
  guint64 frames = 0;
  double points = 0, drawn = 0, cpu_ms = 0, spacing_m = 0;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  std::optional<GstVideoInfo> out_info;
  ti::render::Image image;
};

ti::plugin::PropertyTable<Impl> properties;
guint prop_target = 0;  // parsed by ti_render_set_property before it takes the lock

}  // namespace

struct _TiRender {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiRender, ti_render, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tirender, "tirender", GST_RANK_NONE, TI_TYPE_RENDER)

static GstCaps* ti_render_transform_caps(GstBaseTransform* trans, GstPadDirection direction,
                                         GstCaps* caps, GstCaps* filter) {
  TiRender* self = TI_RENDER(trans);
  const auto [width, height] = ti::gst::with_lock(
      self, [&] { return std::pair(self->impl->settings.width, self->impl->settings.height); });
  GstCaps* out = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    const GstStructure* in = gst_caps_get_structure(caps, i);
    GstStructure* s;
    if (direction == GST_PAD_SINK) {
      s = ti::gst::StructureBuilder("video/x-raw")
              .set("width", gint(width))
              .set("height", gint(height))
              .take();
      GValue formats = G_VALUE_INIT, v = G_VALUE_INIT;
      gst_value_list_init(&formats, 3);
      g_value_init(&v, G_TYPE_STRING);
      for (const char* f : {"RGB", "RGBA", "BGRx"}) {
        g_value_set_string(&v, f);
        gst_value_list_append_value(&formats, &v);
      }
      g_value_unset(&v);
      gst_structure_take_value(s, "format", &formats);
      if (const GValue* fr = gst_structure_get_value(in, "framerate"))
        gst_structure_set_value(s, "framerate", fr);
      else
        gst_structure_set(s, "framerate", GST_TYPE_FRACTION, 0, 1, nullptr);
    } else {
      s = gst_structure_new_empty(ti::gst::kCloudMediaType);
      if (const GValue* fr = gst_structure_get_value(in, "framerate"))
        gst_structure_set_value(s, "framerate", fr);
    }
    gst_caps_append_structure(out, s);
  }
  if (direction == GST_PAD_SRC) {
    // The cloud's frame rate is optional: caps without one are accepted too.
    gst_caps_append_structure(out, gst_structure_new_empty(ti::gst::kCloudMediaType));
  }
  return ti::gst::filtered(out, filter);
}

static gboolean ti_render_set_caps(GstBaseTransform* trans, GstCaps*, GstCaps* outcaps) {
  TiRender* self = TI_RENDER(trans);
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, outcaps)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Cannot use output caps %" GST_PTR_FORMAT, outcaps),
                      (nullptr));
    return FALSE;
  }
  self->impl->out_info = info;
  return TRUE;
}

static gboolean ti_render_transform_size(GstBaseTransform*, GstPadDirection direction, GstCaps*,
                                         gsize, GstCaps* othercaps, gsize* othersize) {
  GstVideoInfo info;
  if (direction != GST_PAD_SINK || !gst_video_info_from_caps(&info, othercaps))
    return FALSE;
  *othersize = GST_VIDEO_INFO_SIZE(&info);
  return TRUE;
}

static gboolean ti_render_start(GstBaseTransform* trans) {
  TiRender* self = TI_RENDER(trans);
  GST_OBJECT_LOCK(self);
  Settings s = self->impl->settings;
  self->impl->stats = Stats{};
  GST_OBJECT_UNLOCK(self);
  try {
    ti::render::Projector(s.camera, s.width, s.height);
    if (s.tiled && (s.width < 3 || s.height < 2))
      throw ti::core::Error("six tiles need at least 3x2 pixels");
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("Cannot render with these settings: %s", e.what()),
                      (nullptr));
    return FALSE;
  }
  return TRUE;
}

// Copies the rendered image into the output frame in its format.
static void write_frame(const ti::render::Image& im, GstVideoFrame* frame) {
  const GstVideoFormat format = GST_VIDEO_FRAME_FORMAT(frame);
  auto* base = static_cast<guint8*>(GST_VIDEO_FRAME_PLANE_DATA(frame, 0));
  const gint stride = GST_VIDEO_FRAME_PLANE_STRIDE(frame, 0);
  for (int y = 0; y < im.height; ++y) {
    guint8* row = base + std::ptrdiff_t(y) * stride;
    const std::size_t first = std::size_t(y) * std::size_t(im.width);
    for (int x = 0; x < im.width; ++x) {
      const std::size_t i = first + std::size_t(x);
      const guint8* c = &im.rgb[3 * i];
      switch (format) {
        case GST_VIDEO_FORMAT_RGBA:
          row[4 * x] = c[0];
          row[4 * x + 1] = c[1];
          row[4 * x + 2] = c[2];
          row[4 * x + 3] = im.covered(i) ? 255 : 0;
          break;
        case GST_VIDEO_FORMAT_BGRx:
          row[4 * x] = c[2];
          row[4 * x + 1] = c[1];
          row[4 * x + 2] = c[0];
          row[4 * x + 3] = 255;
          break;
        default:  // RGB
          row[3 * x] = c[0];
          row[3 * x + 1] = c[1];
          row[3 * x + 2] = c[2];
      }
    }
  }
}

static GstFlowReturn ti_render_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                         GstBuffer* outbuf) {
  TiRender* self = TI_RENDER(trans);
  Impl& impl = *self->impl;
  if (!impl.out_info) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const double t0 = ti::core::thread_cpu_ms();
  GST_OBJECT_LOCK(self);
  Settings s = impl.settings;
  const guint64 frame_index = impl.stats.frames;
  GST_OBJECT_UNLOCK(self);
  ti::core::PointCloud cloud;
  try {
    cloud = ti::gst::cloud_from_buffer(inbuf);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, DECODE, ("Not a valid cloud buffer: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  ti::render::RenderSettings rs;
  rs.width = GST_VIDEO_INFO_WIDTH(&*impl.out_info);
  rs.height = GST_VIDEO_INFO_HEIGHT(&*impl.out_info);
  rs.background = {guint8(s.background >> 16), guint8(s.background >> 8), guint8(s.background)};
  rs.point_spacing_m = s.point_size_m;
  rs.splat_scale = s.splat_scale;
  ti::render::ViewCamera camera = s.camera;
  // Stream time for the orbit; a buffer without a PTS counts as one frame at 15 frames/s.
  const double t_s = GST_BUFFER_PTS_IS_VALID(inbuf) ? double(GST_BUFFER_PTS(inbuf)) / GST_SECOND
                                                    : double(frame_index) / 15.0;
  camera.azimuth_deg = std::fmod(camera.azimuth_deg + s.orbit_deg_s * t_s, 360.0);
  GstFlowReturn ret = GST_FLOW_OK;
  try {
    std::vector<ti::render::Segment> fitted, truth;
    if (s.show_skeleton)
      if (const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(inbuf); fit && fit->skeleton)
        fitted = ti::render::skeleton_bones(*fit->skeleton, fit->link_transforms);
    if (s.show_truth)
      if (const ti::gst::PoseSample* pose = ti::gst::get_pose_meta(inbuf); pose && pose->skeleton)
        truth = ti::render::skeleton_bones(*pose->skeleton, pose->link_transforms);
    const int line = std::max(1, rs.height / 240);
    // Truth first, so that the fitted skeleton is drawn over it.
    const ti::render::Overlay overlays[2] = {{truth, {250, 220, 30}}, {fitted, {40, 230, 60}}};
    ti::render::RenderStats st;
    if (s.tiled) {
      st = ti::render::render_tiled(cloud, camera, rs, impl.image, overlays, line);
    } else {
      st = ti::render::render_cloud(cloud, camera, rs, impl.image);
      for (const ti::render::Overlay& o : overlays)
        ti::render::draw_skeleton(o.bones, camera, o.colour, line, impl.image);
    }
    GstVideoFrame frame;
    if (!gst_video_frame_map(&frame, &*impl.out_info, outbuf, GST_MAP_WRITE)) {
      GST_ELEMENT_ERROR(self, CORE, FAILED, ("Cannot map the output frame"), (nullptr));
      return GST_FLOW_ERROR;
    }
    write_frame(impl.image, &frame);
    gst_video_frame_unmap(&frame);
    const double ms = ti::core::thread_cpu_ms() - t0;
    GST_OBJECT_LOCK(self);
    Stats& stats = impl.stats;
    const double n = double(++stats.frames);
    stats.points += (double(cloud.size()) - stats.points) / n;
    stats.drawn += (double(st.drawn) - stats.drawn) / n;
    stats.cpu_ms += (ms - stats.cpu_ms) / n;
    stats.spacing_m = st.spacing_m;
    GST_OBJECT_UNLOCK(self);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Cannot render the cloud: %s", e.what()), (nullptr));
    ret = GST_FLOW_ERROR;
  }
  return ret;
}

// The target is parsed before the lock: a refused one posts a warning, which takes it.
static void ti_render_set_property(GObject* object, guint id, const GValue* value,
                                   GParamSpec* pspec) {
  TiRender* self = TI_RENDER(object);
  if (id != prop_target) {
    ti::plugin::set_table_property<TiRender, properties>(object, id, value, pspec);
    return;
  }
  const char* text = g_value_get_string(value);
  const std::string target_text = text ? text : kDefaultTarget;
  decltype(ti::render::parse_point("")) target{};
  try {
    target = ti::render::parse_point(target_text);
  } catch (const std::exception& e) {
    GST_ELEMENT_WARNING(self, RESOURCE, SETTINGS, ("Ignoring the target: %s", e.what()), (nullptr));
    return;
  }
  const ti::gst::ObjectLock lock(self);
  self->impl->settings.camera.target_m = target;
  self->impl->settings.target = target_text;  // as given, for reading back
}

// Long as one piece: the vfunc table, then one spec per property, in the order gst-inspect lists.
static void ti_render_class_init(TiRenderClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti_render_set_property;
  gobject_class->get_property = ti::plugin::get_table_property<TiRender, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiRender, &ti_render_parent_class>;
  trans_class->transform_caps = ti_render_transform_caps;
  trans_class->set_caps = ti_render_set_caps;
  trans_class->transform_size = ti_render_transform_size;
  trans_class->transform = ti_render_transform;
  trans_class->start = ti_render_start;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto ready_only = ti::plugin::kReadyOnly;
  const auto playing = ti::plugin::kPlaying;
  properties.add(
      gobject_class,
      g_param_spec_int("width", "Width", "Width of the video, pixels (at least 3 when tiled)", 1,
                       16384, kRender.width, ready_only),
      &Settings::width);
  properties.add(
      gobject_class,
      g_param_spec_int("height", "Height", "Height of the video, pixels (at least 2 when tiled)", 1,
                       16384, kRender.height, ready_only),
      &Settings::height);
  properties.add(
      gobject_class,
      g_param_spec_double("azimuth", "Azimuth",
                          "Camera angle about the vertical axis, degrees (0: from +z, 90: from +x)",
                          -36000, 36000, kCamera.azimuth_deg, playing),
      &Settings::camera, &ti::render::ViewCamera::azimuth_deg);
  properties.add(
      gobject_class,
      g_param_spec_double("elevation", "Elevation", "Camera angle above the horizontal, degrees",
                          -90, 90, kCamera.elevation_deg, playing),
      &Settings::camera, &ti::render::ViewCamera::elevation_deg);
  properties.add(
      gobject_class,
      g_param_spec_double("distance", "Distance", "From the camera to the target, metres", 0.01,
                          1000, kCamera.distance_m, playing),
      &Settings::camera, &ti::render::ViewCamera::distance_m);
  properties.add(gobject_class,
                 g_param_spec_double("fov", "Field of view", "Vertical field of view, degrees", 1,
                                     170, kCamera.fov_deg, playing),
                 &Settings::camera, &ti::render::ViewCamera::fov_deg);
  prop_target = properties.add(
      gobject_class,
      g_param_spec_string("target", "Target",
                          "The point the camera looks at and orbits, \"x,y,z\" in metres (world "
                          "frame, y up; the default is the studio performer's middle)",
                          kDefaultTarget, playing),
      ti::plugin::PropertyTable<Impl>::Set(),  // ti_render_set_property
      [](const Impl& impl, GValue* value) {
        g_value_set_string(value, impl.settings.target.c_str());
      });
  properties.add(gobject_class,
                 g_param_spec_uint("background", "Background", "Background colour, 0xRRGGBB", 0,
                                   0xffffff, 0x000000, playing),
                 &Settings::background);
  properties.add(
      gobject_class,
      g_param_spec_double("orbit", "Orbit",
                          "Turn the camera by this many degrees per second of stream time "
                          "(0: still)",
                          -3600, 3600, 0, playing),
      &Settings::orbit_deg_s);
  properties.add(gobject_class,
                 g_param_spec_boolean(
                     "tiled", "Tiled",
                     "Six views 60 degrees apart from the azimuth on, in 3 columns and 2 rows",
                     FALSE, playing),
                 &Settings::tiled);
  properties.add(
      gobject_class,
      g_param_spec_double("point-size", "Point size",
                          "Spacing of the cloud's points, metres, which sets the splat size (0: "
                          "estimated from each frame)",
                          0, 1, kRender.point_spacing_m, playing),
      &Settings::point_size_m);
  properties.add(gobject_class,
                 g_param_spec_double("splat-scale", "Splat scale",
                                     "Splat edge as a multiple of the projected point spacing",
                                     0.01, 100, kRender.splat_scale, playing),
                 &Settings::splat_scale);
  properties.add(
      gobject_class,
      g_param_spec_boolean("show-skeleton", "Show skeleton",
                           "Draw the skeleton fitted by tiskeltrack (green), when a buffer has one",
                           FALSE, playing),
      &Settings::show_skeleton);
  properties.add(gobject_class,
                 g_param_spec_boolean("show-truth", "Show truth",
                                      "Draw the studio's true pose (yellow), when a buffer has one",
                                      FALSE, playing),
                 &Settings::show_truth);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "frames, points-mean, drawn-mean (points in view), cpu-ms-mean (per "
                         "frame), point-size-last (metres)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("stats")
                                      .set("frames", guint64(st.frames))
                                      .set("points-mean", double(st.points))
                                      .set("drawn-mean", double(st.drawn))
                                      .set("cpu-ms-mean", double(st.cpu_ms))
                                      .set("point-size-last", double(st.spacing_m))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kCloudTemplateCaps,
                               "video/x-raw, format=(string){ RGB, RGBA, BGRx }, width=(int)[1, "
                               "16384], height=(int)[1, 16384], framerate=(fraction)[0/1, "
                               "2147483647/1]");
  ti::plugin::set_metadata(element_class, "Point cloud renderer", "Filter/Converter/Video",
                           "Renders point clouds by splatting, from a virtual camera");
  GST_DEBUG_CATEGORY_INIT(ti_render_debug, "tirender", 0, "point cloud renderer");
}

static void ti_render_init(TiRender* self) {
  self->impl = new Impl();
}
