/**
 * SECTION:element-titrinocular
 * @title: titrinocular
 *
 * Depth and registered colour from one camera cluster by trinocular stereo matching.
 *
 * The input is `video/x-ti-cluster` (three monochrome images and a colour image, the calibration
 * in the caps), the output `video/x-ti-rgbd`: depth in millimetres along the reference camera's
 * axis (0 = no data) and colour from the colour camera, both on the reference camera's pixel
 * grid. The output caps carry the same calibration.
 *
 * Per frame (lib/stereo, docs/stereo.md): undistortion and common rectification of the triplet;
 * background subtraction per camera (running Gaussian average per pixel, learnt from the first
 * #titrinocular:learn-frames frames, then from background pixels only); multi-baseline matching
 * of both pairs in the reference camera's inverse-depth space (census and intensity costs,
 * semi-global aggregation, sub-pixel refinement, uniqueness, cross and speckle checks); colour
 * from the colour camera with a visibility test.
 *
 * While the background is being learnt the output has no depth. The element posts an element
 * message `ti-background-learnt` (field `frames`) when learning ends, and #titrinocular:stats
 * reports the time per stage.
 *
 * ## Example launch lines
 *
 * The studio's cluster 0 after ten frames of the empty studio to learn the background from:
 * |[
 * gst-launch-1.0 tistudiosrc empty-frames=10 num-buffers=40 ! titrinocular ! fakesink
 * ]|
 *
 * Cluster 1's depth beside its colour, one PNG file per frame:
 * |[
 * gst-launch-1.0 tistudiosrc cluster=1 empty-frames=10 num-buffers=40 ! titrinocular ! \
 *     tirgbdview ! videoconvert ! pngenc ! multifilesink location=depth-%04d.png
 * ]|
 *
 * Middlebury's Tsukuba images as a cluster (rig: docs/examples/tsukuba.yaml; docs/stereo.md):
 * |[
 * gst-launch-1.0 ticlustermux name=m rig=tsukuba.yaml cluster=0 ! \
 *     titrinocular background-mode=none min-depth=3 max-depth=20 fill-holes=true ! \
 *     tirgbdview mode=depth near=3 far=12 ! videoconvert ! pngenc ! filesink location=d.png \
 *   filesrc location=col3.ppm ! pnmdec ! videoconvert ! video/x-raw,format=GRAY8 ! \
 *     imagefreeze num-buffers=1 ! m.sink_ref \
 *   filesrc location=col4.ppm ! pnmdec ! videoconvert ! video/x-raw,format=GRAY8 ! \
 *     imagefreeze num-buffers=1 ! m.sink_second \
 *   filesrc location=col2.ppm ! pnmdec ! videoconvert ! video/x-raw,format=GRAY8 ! \
 *     imagefreeze num-buffers=1 ! m.sink_third \
 *   filesrc location=col3.ppm ! pnmdec ! videoconvert ! video/x-raw,format=RGB ! \
 *     imagefreeze num-buffers=1 ! m.sink_colour
 * ]|
 *
 * See also: #tistudiosrc, #ticlustermux, #tirgbdview, #tirgbdenc, #tifuse
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <array>
#include <exception>
#include <memory>
#include <optional>
#include <string>

#include "core/error.h"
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
#include "stereo/trinocular.h"
#include "ti-enums.h"
#include "titrinocularenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_trinocular_debug);
#define GST_CAT_DEFAULT ti_trinocular_debug

#define TI_TYPE_TRINOCULAR (ti_trinocular_get_type())
G_DECLARE_FINAL_TYPE(TiTrinocular, ti_trinocular, TI, TRINOCULAR, GstBaseTransform)

namespace {

const ti::stereo::TrinocularOptions kDefaults{};

struct Settings {
  TiBackgroundMode background_mode = TI_BACKGROUND_ADAPTIVE;
  ti::stereo::BackgroundOptions background = kDefaults.background;
  ti::stereo::MatcherOptions matcher = kDefaults.matcher;
  unsigned plate_requests = 0;  // each take-plate action counts up
};

struct Stats {
  guint64 frames = 0, learning_frames = 0;
  double rectify_ms = 0, background_ms = 0, match_ms = 0, output_ms = 0;  // totals
  int hypotheses = 0, foreground = 0, depth_pixels = 0;                   // last frame
  bool learning = false;
};

struct State {
  std::unique_ptr<ti::stereo::TrinocularDepth> depth;
  ti::gst::ClusterStreamInfo info;
  unsigned plate_requests_seen = 0;
  ti::stereo::BackgroundOptions background;  // applied to depth
  bool was_learning = false;
  guint64 learnt_frames = 0;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  // Touched only with streaming stopped (start, stop) or from the streaming thread.
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;

ti::stereo::BackgroundMode to_mode(TiBackgroundMode m) {
  switch (m) {
    case TI_BACKGROUND_PLATE:
      return ti::stereo::BackgroundMode::kPlate;
    case TI_BACKGROUND_NONE:
      return ti::stereo::BackgroundMode::kNone;
    case TI_BACKGROUND_ADAPTIVE:
    default:
      return ti::stereo::BackgroundMode::kAdaptive;
  }
}

bool same_background(const ti::stereo::BackgroundOptions& a,
                     const ti::stereo::BackgroundOptions& b) {
  return a.mode == b.mode && a.learn_frames == b.learn_frames &&
         a.learning_rate == b.learning_rate && a.threshold == b.threshold &&
         a.min_sigma == b.min_sigma;
}

}  // namespace

struct _TiTrinocular {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiTrinocular, ti_trinocular, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(titrinocular, "titrinocular", GST_RANK_NONE, TI_TYPE_TRINOCULAR)

static gboolean ti_trinocular_start(GstBaseTransform* trans) {
  TiTrinocular* self = TI_TRINOCULAR(trans);
  self->impl->state.emplace();
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = {};
    self->impl->state->plate_requests_seen = self->impl->settings.plate_requests;
  }
  return TRUE;
}

static gboolean ti_trinocular_stop(GstBaseTransform* trans) {
  TI_TRINOCULAR(trans)->impl->state.reset();
  return TRUE;
}

static gboolean ti_trinocular_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps*) {
  TiTrinocular* self = TI_TRINOCULAR(trans);
  if (!self->impl->state)
    self->impl->state.emplace();
  State& st = *self->impl->state;
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  ti::gst::ClusterStreamInfo info;
  try {
    info = ti::gst::parse_cluster_caps(incaps);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("Bad cluster caps: %s", e.what()), (nullptr));
    return FALSE;
  }
  const ti::core::Camera& colour = info.cluster.camera(ti::core::CameraRole::kColour);
  if (colour.width != info.width || colour.height != info.height) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("The colour camera is calibrated for %dx%d but the stream is %dx%d",
                       colour.width, colour.height, info.width, info.height),
                      (nullptr));
    return FALSE;
  }
  // The same camera cluster again (a new frame rate, say): keep the learnt background.
  if (st.depth && st.info.cluster == info.cluster && st.info.width == info.width &&
      st.info.height == info.height) {
    st.info = info;
    return TRUE;
  }
  ti::stereo::TrinocularOptions options;
  options.background = s.background;
  options.background.mode = to_mode(s.background_mode);
  options.matcher = s.matcher;
  try {
    st.depth = std::make_unique<ti::stereo::TrinocularDepth>(info.cluster, options);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, SETTINGS,
                      ("Cannot compute depth for cluster %d: %s", info.cluster.id, e.what()),
                      (nullptr));
    st.depth.reset();
    return FALSE;
  }
  st.info = info;
  st.background = options.background;
  st.was_learning = false;
  st.learnt_frames = 0;
  const ti::stereo::RectifiedGeometry& g = st.depth->geometry();
  GST_INFO_OBJECT(self,
                  "cluster %d, %dx%d: rectified %dx%d, f %.1f px, %d hypotheses from %.2f to "
                  "%.2f m",
                  info.cluster.id, info.width, info.height, g.width, g.height, g.f,
                  st.depth->hypotheses(), s.matcher.min_depth_m, s.matcher.max_depth_m);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.hypotheses = st.depth->hypotheses();
  }
  return TRUE;
}

static GstFlowReturn ti_trinocular_prepare_output_buffer(GstBaseTransform* trans, GstBuffer* input,
                                                         GstBuffer** outbuf) {
  TiTrinocular* self = TI_TRINOCULAR(trans);
  if (!self->impl->state || !self->impl->state->depth) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("Not negotiated"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const gsize pixels = gsize(self->impl->state->info.width) * self->impl->state->info.height;
  *outbuf = gst_buffer_new();
  gst_buffer_append_memory(*outbuf, gst_allocator_alloc(nullptr, 2 * pixels, nullptr));
  gst_buffer_append_memory(*outbuf, gst_allocator_alloc(nullptr, 3 * pixels, nullptr));
  // Timestamps, flags and metas (the studio's true pose, for instance) go along.
  GST_BASE_TRANSFORM_GET_CLASS(trans)->copy_metadata(trans, input, *outbuf);
  return GST_FLOW_OK;
}

// The property changes that apply between frames: the background options (a new mode or
// learning length starts learning again) and a take-plate request. Returns the options in use.
static ti::stereo::BackgroundOptions apply_settings(TiTrinocular* self, State& st) {
  ti::stereo::BackgroundOptions background;
  unsigned plate_requests = 0;
  {
    const ti::gst::ObjectLock lock(self);
    background = self->impl->settings.background;
    background.mode = to_mode(self->impl->settings.background_mode);
    plate_requests = self->impl->settings.plate_requests;
  }
  if (!same_background(background, st.background)) {
    // A new mode or learning length starts learning again (BackgroundModel::set_options).
    if (background.mode != st.background.mode ||
        background.learn_frames != st.background.learn_frames)
      st.learnt_frames = 0;
    st.depth->set_background_options(background);
    st.background = background;
  }
  if (plate_requests != st.plate_requests_seen) {
    st.plate_requests_seen = plate_requests;
    st.depth->restart_background();
    st.learnt_frames = 0;  // the plate counts from here, also when it was being learnt
    GST_INFO_OBJECT(self, "taking a new background plate");
  }
  return background;
}

// One frame in the statistics, under the object lock (the stats property reads them so).
static void count_frame(TiTrinocular* self, const ti::stereo::TrinocularStats& fs) {
  const ti::gst::ObjectLock lock(self);
  Stats& s = self->impl->stats;
  s.frames++;
  s.learning_frames += fs.learning;
  s.rectify_ms += fs.rectify_ms;
  s.background_ms += fs.background_ms;
  s.match_ms += fs.match_ms;
  s.output_ms += fs.output_ms;
  s.foreground = fs.match.foreground;
  s.depth_pixels = fs.depth_pixels;
  s.learning = fs.learning;
}

static GstFlowReturn ti_trinocular_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                             GstBuffer* outbuf) {
  TiTrinocular* self = TI_TRINOCULAR(trans);
  State& st = *self->impl->state;
  const int w = st.info.width, h = st.info.height;
  std::optional<ti::gst::ClusterBufferView> in;
  std::optional<ti::gst::RgbdBufferView> out;
  try {
    in.emplace(inbuf, w, h);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("%s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  if (!ti::gst::map_rgbd_output(GST_ELEMENT(self), outbuf, w, h, out))
    return GST_FLOW_ERROR;

  const ti::stereo::BackgroundOptions background = apply_settings(self, st);

  ti::stereo::TrinocularStats fs;
  try {
    auto image = [&](int role, int type) {
      return cv::Mat(h, w, type, const_cast<std::uint8_t*>(in->image(role).data()));
    };
    const std::array<cv::Mat, 3> gray = {image(0, CV_8UC1), image(1, CV_8UC1), image(2, CV_8UC1)};
    const cv::Mat colour = image(3, CV_8UC3);
    // The output memories, as images: process() writes into them.
    fs = st.depth->process(gray, colour, out->frame());
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Depth computation failed: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }

  if (fs.learning)
    ++st.learnt_frames;
  // Switching to background-mode=none ends learning without a plate: nothing to announce.
  const bool learnt_now =
      st.was_learning && !fs.learning && background.mode != ti::stereo::BackgroundMode::kNone;
  st.was_learning = fs.learning;
  count_frame(self, fs);
  GST_LOG_OBJECT(self,
                 "frame %" GST_TIME_FORMAT
                 ": %d foreground px, %d with depth, %.2f ms (match "
                 "%.2f)",
                 GST_TIME_ARGS(GST_BUFFER_PTS(inbuf)), fs.match.foreground, fs.depth_pixels,
                 fs.rectify_ms + fs.background_ms + fs.match_ms + fs.output_ms, fs.match_ms);
  if (learnt_now) {
    GST_INFO_OBJECT(self, "background learnt from %" G_GUINT64_FORMAT " frames", st.learnt_frames);
    gst_element_post_message(
        GST_ELEMENT(self),
        gst_message_new_element(GST_OBJECT(self), ti::gst::StructureBuilder("ti-background-learnt")
                                                      .set("frames", guint64(st.learnt_frames))
                                                      .take()));
    st.learnt_frames = 0;
  }
  return GST_FLOW_OK;
}

// The take-plate action: learn a new plate from the next learn-frames frames.
static void ti_trinocular_take_plate(TiTrinocular* self) {
  const ti::gst::ObjectLock lock(self);
  self->impl->settings.plate_requests++;
}

// Long as one piece: the vfunc table, then one spec per property, in the order gst-inspect lists.
static void ti_trinocular_class_init(TiTrinocularClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiTrinocular, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiTrinocular, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiTrinocular, &ti_trinocular_parent_class>;
  trans_class->start = ti_trinocular_start;
  trans_class->stop = ti_trinocular_stop;
  trans_class->transform_caps =
      ti::plugin::transform_media_type<ti::gst::kClusterMediaType, ti::gst::kRgbdMediaType>;
  trans_class->set_caps = ti_trinocular_set_caps;
  trans_class->prepare_output_buffer = ti_trinocular_prepare_output_buffer;
  trans_class->transform = ti_trinocular_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto playing = ti::plugin::kPlaying;
  const auto ready_only = ti::plugin::kReadyOnly;
  const ti::stereo::BackgroundOptions& b = kDefaults.background;
  const ti::stereo::MatcherOptions& m = kDefaults.matcher;
  properties.add(
      gobject_class,
      g_param_spec_enum("background-mode", "Background mode",
                        "adaptive: learn the first frames as the background plate, then keep "
                        "learning from background pixels; plate: learn, then keep the plate "
                        "fixed; none: no subtraction, match every pixel (changing it restarts "
                        "learning)",
                        TI_TYPE_BACKGROUND_MODE, TI_BACKGROUND_ADAPTIVE, playing),
      &Settings::background_mode);
  properties.add(
      gobject_class,
      g_param_spec_int("learn-frames", "Learn frames",
                       "Frames averaged into the background plate before depth is computed "
                       "(they show the empty scene; changing it restarts learning)",
                       1, 100000, b.learn_frames, playing),
      &Settings::background, &ti::stereo::BackgroundOptions::learn_frames);
  properties.add(
      gobject_class,
      g_param_spec_double("learning-rate", "Learning rate",
                          "Adaptive mode: weight of a new frame in each background pixel's "
                          "running mean and variance (0 = never update)",
                          0.0, 1.0, b.learning_rate, playing),
      &Settings::background, &ti::stereo::BackgroundOptions::learning_rate);
  properties.add(
      gobject_class,
      g_param_spec_double("threshold", "Threshold",
                          "A pixel is foreground when it differs from the background mean by "
                          "more than this many standard deviations",
                          0.5, 100.0, b.threshold, playing),
      &Settings::background, &ti::stereo::BackgroundOptions::threshold);
  /**
   * titrinocular::take-plate:
   *
   * Action signal: learn a new background plate from the next #titrinocular:learn-frames
   * frames (the scene must be empty). The stats' learning field says when it is learnt, and
   * the "ti-background-learnt" message announces it.
   */
  g_signal_new_class_handler(
      "take-plate", G_TYPE_FROM_CLASS(klass), (GSignalFlags)(G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
      G_CALLBACK(ti_trinocular_take_plate), nullptr, nullptr, nullptr, G_TYPE_NONE, 0);
  properties.add(
      gobject_class,
      g_param_spec_double("min-depth", "Minimum depth",
                          "Nearest depth searched, metres along the rectified reference axis", 0.05,
                          1000.0, m.min_depth_m, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::min_depth_m);
  properties.add(
      gobject_class,
      g_param_spec_double("max-depth", "Maximum depth", "Farthest depth searched, metres", 0.1,
                          10000.0, m.max_depth_m, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::max_depth_m);
  properties.add(
      gobject_class,
      g_param_spec_int("p1", "P1",
                       "Semi-global matching penalty for a change of one depth step between "
                       "neighbours (cost units: census bits)",
                       0, 2000, m.p1, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::p1);
  properties.add(
      gobject_class,
      g_param_spec_int("p2", "P2",
                       "Semi-global matching penalty for a larger depth jump (at least p1; "
                       "lowered across intensity edges)",
                       0, 2000, m.p2, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::p2);
  properties.add(
      gobject_class,
      g_param_spec_int("paths", "Paths",
                       "Semi-global matching paths: 4 (rows and columns) or 8 (and the "
                       "diagonals: a little more robust on cluttered scenes, 1.4 times the "
                       "matching time); other values are rounded to one of them",
                       4, 8, m.paths, ready_only),
      [](Impl& impl, const GValue* value) {
        impl.settings.matcher.paths = g_value_get_int(value) >= 8 ? 8 : 4;
      },
      [](const Impl& impl, GValue* value) { g_value_set_int(value, impl.settings.matcher.paths); });
  properties.add(
      gobject_class,
      g_param_spec_int("uniqueness", "Uniqueness",
                       "Percent by which the best depth's cost must beat every depth more than "
                       "one step away; 0 = only ties are rejected",
                       0, 100, m.uniqueness_percent, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::uniqueness_percent);
  properties.add(
      gobject_class,
      g_param_spec_boolean("cross-check", "Cross check",
                           "Keep a depth only when matching back from the second or the third "
                           "camera agrees to within one step",
                           m.cross_check, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::cross_check);
  properties.add(
      gobject_class,
      g_param_spec_int("speckle-size", "Speckle size",
                       "Remove connected depth regions smaller than this many pixels (at "
                       "320x240; scaled with the image area); 0 = keep all",
                       0, 1000000, m.speckle_size, ready_only),
      &Settings::matcher, &ti::stereo::MatcherOptions::speckle_size);
  properties.add(gobject_class,
                 g_param_spec_boolean("fill-holes", "Fill holes",
                                      "Give rejected foreground pixels the farther of their row "
                                      "neighbours' depths (dense output, e.g. for evaluations)",
                                      m.fill_holes, ready_only),
                 &Settings::matcher, &ti::stereo::MatcherOptions::fill_holes);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "frames, learning-frames, learning, hypotheses, foreground-pixels and "
                         "depth-pixels (last frame), mean-ms and per stage mean-rectify-ms, "
                         "mean-background-ms, mean-match-ms, mean-output-ms (CPU time of the "
                         "streaming thread)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        const double k = st.frames ? 1.0 / double(st.frames) : 0.0;
        g_value_take_boxed(
            value,
            ti::gst::StructureBuilder("application/x-ti-trinocular-stats")
                .set("frames", guint64(st.frames))
                .set("learning-frames", guint64(st.learning_frames))
                .set("learning", bool(st.learning))
                .set("hypotheses", gint(st.hypotheses))
                .set("foreground-pixels", gint(st.foreground))
                .set("depth-pixels", gint(st.depth_pixels))
                .set("mean-ms",
                     double((st.rectify_ms + st.background_ms + st.match_ms + st.output_ms) * k))
                .set("mean-rectify-ms", double(st.rectify_ms * k))
                .set("mean-background-ms", double(st.background_ms * k))
                .set("mean-match-ms", double(st.match_ms * k))
                .set("mean-output-ms", double(st.output_ms * k))
                .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kClusterTemplateCaps,
                               ti::gst::kRgbdTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "Trinocular depth", "Filter/Converter/Video/Depth",
      "Depth and registered colour from a camera cluster: rectification, background "
      "subtraction and multi-baseline trinocular matching");
  gst_type_mark_as_plugin_api(TI_TYPE_BACKGROUND_MODE, (GstPluginAPIFlags)0);
  GST_DEBUG_CATEGORY_INIT(ti_trinocular_debug, "titrinocular", 0, "trinocular depth");
}

static void ti_trinocular_init(TiTrinocular* self) {
  self->impl = new Impl();
}
