/**
 * SECTION:element-tiskeltrack
 * @title: tiskeltrack
 *
 * Fits an articulated skeleton to every point cloud (application/x-ti-cloud) by articulated ICP.
 *
 * The tracker is lib/skeleton/tracker.h (docs/tracking.md); the element attaches the fit to the
 * buffer as a TiSkeletonMeta: the pose, each link's transform, the joint positions, the tracking
 * state and, with #tiskeltrack:segmentation, the link of every point. The cloud passes unchanged.
 *
 * The skeleton and its pose in the first frame come from #tiskeltrack:skeleton and
 * #tiskeltrack:initial-pose (JSON files, docs/skeleton-file.md; the skeleton may also be a BVH
 * file's hierarchy) or, when those are not set, from the first buffer's TiPoseMeta (tistudiosrc's
 * true pose, carried through titrinocular and tifuse), or, when there is neither (a real rig) or
 * #tiskeltrack:start is `calibration-pose`, from the performer standing in a T-pose or an A-pose
 * (#tiskeltrack:calibration-pose; docs/tracking.md): until the skeleton measured from the cloud
 * fits, frames are dropped and a `ti-skeltrack-waiting` message (`reason`, `frames` dropped so
 * far) says why, once a second.
 *
 * With #tiskeltrack:post-messages, every frame posts an element message "ti-skeleton" with the
 * fields timestamp (guint64, running time), state (string: tracking, lost, recovered),
 * matched-fraction and rms-m (double), link-names (array of strings) and joint-positions (array
 * of doubles, x, y, z per link in metres, world frame).
 *
 * When a frame fits badly (too few points match, or badly) it is reported lost, the skeleton
 * keeps its last good pose, and the next frames search for the performer again.
 *
 * The input caps' `views` (the clusters' reference cameras, which tifuse sets) go to the
 * tracker for its free-space term (docs/tracking.md; off in the tracker's defaults); malformed
 * views are a negotiation error.
 *
 * ## Example launch lines
 *
 * PLY clouds of a real capture tracked from a skeleton file and a first pose, joints on the bus:
 * |[
 * gst-launch-1.0 -m multifilesrc location=cloud-%04d.ply caps=application/x-ply ! tiplydec ! \
 *     tiskeltrack skeleton=actor.json initial-pose=first.json post-messages=true ! fakesink
 * ]|
 *
 * The studio's performer (one of the twelve clusters) tracked and shown with its skeleton:
 * |[
 * gst-launch-1.0 tifuse name=f ! tiskeltrack ! tirender show-skeleton=true ! videoconvert ! \
 *     autovideosink  tistudiosrc cluster=0 output=rgbd ! queue ! f.sink_0
 * ]|
 *
 * See also: #tiskelenc, #tifuse, #tirender
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include <exception>
#include <memory>
#include <optional>
#include <string>

#include "core/error.h"
#include "elements.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/pad_template.h"
#include "gst/skeleton_meta.h"
#include "gst/skeleton_source.h"
#include "param_flags.h"
#include "skeleton/tracker.h"
#include "start_properties.h"
#include "ti-enums.h"
#include "tiskeletonenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_skel_track_debug);
#define GST_CAT_DEFAULT ti_skel_track_debug

#define TI_TYPE_SKEL_TRACK (ti_skel_track_get_type())
G_DECLARE_FINAL_TYPE(TiSkelTrack, ti_skel_track, TI, SKEL_TRACK, GstBaseTransform)

namespace {

const ti::skeleton::TrackerOptions kDefaults{};

// Where the links' radii come from (property `radii`; the values of ti::gst::RadiiSource).
enum Radii { kRadiiAuto, kRadiiSkeleton, kRadiiMeasure };
static_assert(int(ti::gst::RadiiSource::kMeasure) == kRadiiMeasure);

enum {
  PROP_0,
  PROP_SKELETON,
  PROP_INITIAL_POSE,
  PROP_VOXEL_SIZE,
  PROP_ITERATIONS,
  PROP_PREDICT,
  PROP_LIMB_SEARCH,
  PROP_RADII,
  PROP_START,
  PROP_CALIBRATION_POSE,
  PROP_SEGMENTATION,
  PROP_POST_MESSAGES,
  PROP_STATS,
};

struct Settings {
  std::string skeleton_path, pose_path;
  double voxel_m = kDefaults.voxel_m;
  int iterations = kDefaults.global_iterations;
  bool predict = kDefaults.predict;
  bool limb_search = kDefaults.limb_search;
  int radii = kRadiiAuto;
  TiStartMode start = TI_START_AUTO;
  TiCalibrationPose calibration_pose = TI_CALIBRATION_POSE_ANY;
  bool segmentation = true;
  bool post_messages = false;
};

struct Stats {
  guint64 frames = 0, tracked = 0, lost = 0, recovered = 0, limbs_searched = 0;
  double subsample_ms = 0, correspondence_ms = 0, hierarchical_ms = 0, global_ms = 0,
         limb_search_ms = 0, recovery_ms = 0, total_ms = 0;  // totals
  double matched_fraction = 0, rms_m = 0;                    // last frame
  std::string state = "none";
  guint views = 0;  // cameras in the input caps, for the free-space term
};

struct State {
  ti::gst::SkeletonFiles files;  // read at start
  std::shared_ptr<const ti::core::Skeleton> skeleton;
  std::unique_ptr<ti::skeleton::ArticulatedTracker> tracker;
  std::vector<ti::core::Camera> views;  // of the input caps (tifuse's), for the free-space term
  guint64 frames = 0;
  ti::gst::StartWait wait;  // for the calibration pose
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  // Touched only with streaming stopped (start, stop) or from the streaming thread.
  std::optional<State> state;
};

}  // namespace

struct _TiSkelTrack {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiSkelTrack, ti_skel_track, GST_TYPE_BASE_TRANSFORM)

static GType ti_skel_track_radii_get_type() {
  static gsize type = 0;
  static const GEnumValue values[] = {
      {kRadiiAuto, "Measured when the skeleton is a BVH file's, else the skeleton's", "auto"},
      {kRadiiSkeleton, "The skeleton's", "skeleton"},
      {kRadiiMeasure, "Measured from the first frame", "measure"},
      {0, nullptr, nullptr}};
  if (g_once_init_enter(&type))
    g_once_init_leave(&type, g_enum_register_static("TiSkelTrackRadii", values));
  return type;
}
GST_ELEMENT_REGISTER_DEFINE(tiskeltrack, "tiskeltrack", GST_RANK_NONE, TI_TYPE_SKEL_TRACK)

static Settings copy_settings(TiSkelTrack* self) {
  GST_OBJECT_LOCK(self);
  Settings s = self->impl->settings;
  GST_OBJECT_UNLOCK(self);
  return s;
}

static gboolean ti_skel_track_start(GstBaseTransform* trans) {
  auto* self = TI_SKEL_TRACK(trans);
  const Settings s = copy_settings(self);
  State st;
  try {
    st.files = ti::gst::load_skeleton_files(s.skeleton_path, s.pose_path);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, READ, ("%s", e.what()), (nullptr));
    return FALSE;
  }
  self->impl->state = std::move(st);
  GST_OBJECT_LOCK(self);
  self->impl->stats = Stats{};
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static gboolean ti_skel_track_stop(GstBaseTransform* trans) {
  TI_SKEL_TRACK(trans)->impl->state.reset();
  return TRUE;
}

// The cameras of the input's `views` (tifuse's caps), for the tracker's free-space term.
static gboolean ti_skel_track_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps*) {
  auto* self = TI_SKEL_TRACK(trans);
  if (!self->impl->state)
    return TRUE;
  State& st = *self->impl->state;
  if (!ti::gst::take_cloud_views(GST_ELEMENT(self), incaps, st.views, st.tracker.get()))
    return FALSE;
  GST_OBJECT_LOCK(self);
  self->impl->stats.views = guint(st.views.size());
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

enum class Start { kReady, kWaiting, kError };

// Builds the tracker on the first frame: the skeleton and pose from the files, the buffer's
// TiPoseMeta, or the performer's calibration pose (kWaiting while it is not seen).
static Start initialise(TiSkelTrack* self, State& st, const Settings& s, GstBuffer* buf,
                        const ti::core::PointCloud& cloud, double t_s) {
  ti::skeleton::TrackerOptions options;
  options.voxel_m = s.voxel_m;
  options.global_iterations = s.iterations;
  options.predict = s.predict;
  options.limb_search = s.limb_search;
  std::optional<ti::gst::FirstPose> start;
  try {
    start = ti::gst::first_pose_or_wait(GST_ELEMENT(self), "ti-skeltrack-waiting", st.wait,
                                        st.files, buf, cloud, t_s, ti::gst::StartMode(s.start),
                                        ti::skeleton::StartPose(s.calibration_pose));
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("%s", e.what()), (nullptr));
    return Start::kError;
  }
  if (!start)
    return Start::kWaiting;
  ti::gst::FirstPose& first = *start;
  st.tracker = ti::gst::start_tracker(first, cloud, t_s, options, ti::gst::RadiiSource(s.radii),
                                      st.files.bvh, st.views);
  st.skeleton = first.skeleton;
  if (st.tracker->options().measure_radii)
    for (const ti::core::Link& link : st.skeleton->links)
      GST_INFO_OBJECT(self, "radius of %s measured: %.1f mm", link.name.c_str(),
                      1e3 * link.radius_m);
  GST_INFO_OBJECT(self, "tracking %d links; model of %zu points from %zu", st.skeleton->size(),
                  st.tracker->model().points, cloud.size());
  return Start::kReady;
}

static void post_fit(TiSkelTrack* self, const ti::gst::SkeletonFit& fit, GstClockTime running) {
  GValue names = G_VALUE_INIT, joints = G_VALUE_INIT, v = G_VALUE_INIT;
  gst_value_array_init(&names, guint(fit.skeleton->size()));
  gst_value_array_init(&joints, guint(3 * fit.skeleton->size()));
  for (int l = 0; l < fit.skeleton->size(); ++l) {
    g_value_init(&v, G_TYPE_STRING);
    g_value_set_string(&v, fit.skeleton->links[l].name.c_str());
    gst_value_array_append_and_take_value(&names, &v);
    for (int a = 0; a < 3; ++a) {
      g_value_init(&v, G_TYPE_DOUBLE);
      g_value_set_double(&v, fit.joint_positions_m[l][a]);
      gst_value_array_append_and_take_value(&joints, &v);
    }
  }
  GstStructure* s =
      gst_structure_new("ti-skeleton", "timestamp", G_TYPE_UINT64, guint64(running), "state",
                        G_TYPE_STRING, fit.state.c_str(), "matched-fraction", G_TYPE_DOUBLE,
                        fit.matched_fraction, "rms-m", G_TYPE_DOUBLE, fit.rms_m, nullptr);
  gst_structure_take_value(s, "link-names", &names);
  gst_structure_take_value(s, "joint-positions", &joints);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

static GstFlowReturn ti_skel_track_transform_ip(GstBaseTransform* trans, GstBuffer* buf) {
  auto* self = TI_SKEL_TRACK(trans);
  State& st = *self->impl->state;
  const Settings s = copy_settings(self);
  ti::core::PointCloud cloud;
  try {
    cloud = ti::gst::cloud_from_buffer(buf);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, DECODE, ("Bad cloud buffer: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  const GstClockTime pts = GST_BUFFER_PTS(buf);
  const double t_s =
      GST_CLOCK_TIME_IS_VALID(pts) ? double(pts) / GST_SECOND : double(st.frames) / 15.0;
  ++st.frames;

  ti::gst::SkeletonFit fit;
  ti::skeleton::FrameStats frame;
  auto state = ti::skeleton::TrackState::kTracking;  // the first frame defines the pose
  try {
    if (!st.tracker) {
      switch (initialise(self, st, s, buf, cloud, t_s)) {
        case Start::kError:
          return GST_FLOW_ERROR;
        case Start::kWaiting:
          return GST_BASE_TRANSFORM_FLOW_DROPPED;
        case Start::kReady:
          break;
      }
      const ti::core::Pose& pose = st.tracker->pose();
      fit.pose = pose;
      fit.link_transforms = ti::core::forward_kinematics(*st.skeleton, pose);
      fit.joint_positions_m = ti::core::joint_positions(*st.skeleton, fit.link_transforms);
      fit.matched_fraction = 1;
    } else {
      ti::skeleton::TrackResult r = st.tracker->track(cloud, t_s);
      fit.pose = std::move(r.pose);
      fit.link_transforms = std::move(r.link_transforms);
      fit.joint_positions_m = std::move(r.joint_positions_m);
      state = r.state;
      fit.matched_fraction = r.stats.matched_fraction;
      fit.rms_m = r.stats.rms_m;
      frame = r.stats;
      if (s.segmentation) {
        auto labels = std::make_shared<std::vector<std::int8_t>>();
        st.tracker->last_labels(*labels);
        fit.labels = std::move(labels);
      }
    }
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Tracking failed: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  fit.skeleton = st.skeleton;
  fit.state = ti::skeleton::state_name(state);
  const bool lost = state == ti::skeleton::TrackState::kLost;
  if (lost)
    GST_DEBUG_OBJECT(self, "frame %" G_GUINT64_FORMAT " lost (%.0f %% matched, rms %.1f mm)",
                     st.frames, 100 * fit.matched_fraction, 1e3 * fit.rms_m);

  GST_OBJECT_LOCK(self);
  Stats& stats = self->impl->stats;
  ++stats.frames;
  stats.tracked += !lost;
  stats.lost += lost;
  stats.recovered += state == ti::skeleton::TrackState::kRecovered;
  stats.limbs_searched += guint64(frame.limbs_searched);
  stats.subsample_ms += frame.subsample_ms;
  stats.correspondence_ms += frame.correspondence_ms;
  stats.hierarchical_ms += frame.hierarchical_ms;
  stats.global_ms += frame.global_ms;
  stats.limb_search_ms += frame.limb_search_ms;
  stats.recovery_ms += frame.recovery_ms;
  stats.total_ms += frame.total_ms;
  stats.matched_fraction = fit.matched_fraction;
  stats.rms_m = fit.rms_m;
  stats.state = fit.state;
  GST_OBJECT_UNLOCK(self);

  if (s.post_messages)
    post_fit(self, fit,
             gst_segment_to_running_time(&trans->segment, GST_FORMAT_TIME, GST_BUFFER_PTS(buf)));
  ti::gst::add_skeleton_meta(buf, std::move(fit));
  return GST_FLOW_OK;
}

static void ti_skel_track_set_property(GObject* object, guint id, const GValue* value,
                                       GParamSpec* pspec) {
  auto* self = TI_SKEL_TRACK(object);
  GST_OBJECT_LOCK(self);
  Settings& s = self->impl->settings;
  switch (id) {
    case PROP_SKELETON:
      s.skeleton_path = g_value_get_string(value) ? g_value_get_string(value) : "";
      break;
    case PROP_INITIAL_POSE:
      s.pose_path = g_value_get_string(value) ? g_value_get_string(value) : "";
      break;
    case PROP_VOXEL_SIZE:
      s.voxel_m = g_value_get_double(value);
      break;
    case PROP_ITERATIONS:
      s.iterations = g_value_get_int(value);
      break;
    case PROP_PREDICT:
      s.predict = g_value_get_boolean(value);
      break;
    case PROP_LIMB_SEARCH:
      s.limb_search = g_value_get_boolean(value);
      break;
    case PROP_RADII:
      s.radii = g_value_get_enum(value);
      break;
    case PROP_START:
      s.start = TiStartMode(g_value_get_enum(value));
      break;
    case PROP_CALIBRATION_POSE:
      s.calibration_pose = TiCalibrationPose(g_value_get_enum(value));
      break;
    case PROP_SEGMENTATION:
      s.segmentation = g_value_get_boolean(value);
      break;
    case PROP_POST_MESSAGES:
      s.post_messages = g_value_get_boolean(value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_skel_track_get_property(GObject* object, guint id, GValue* value,
                                       GParamSpec* pspec) {
  auto* self = TI_SKEL_TRACK(object);
  GST_OBJECT_LOCK(self);
  const Settings& s = self->impl->settings;
  const Stats& st = self->impl->stats;
  switch (id) {
    case PROP_SKELETON:
      g_value_set_string(value, s.skeleton_path.c_str());
      break;
    case PROP_INITIAL_POSE:
      g_value_set_string(value, s.pose_path.c_str());
      break;
    case PROP_VOXEL_SIZE:
      g_value_set_double(value, s.voxel_m);
      break;
    case PROP_ITERATIONS:
      g_value_set_int(value, s.iterations);
      break;
    case PROP_PREDICT:
      g_value_set_boolean(value, s.predict);
      break;
    case PROP_LIMB_SEARCH:
      g_value_set_boolean(value, s.limb_search);
      break;
    case PROP_RADII:
      g_value_set_enum(value, s.radii);
      break;
    case PROP_START:
      g_value_set_enum(value, s.start);
      break;
    case PROP_CALIBRATION_POSE:
      g_value_set_enum(value, s.calibration_pose);
      break;
    case PROP_SEGMENTATION:
      g_value_set_boolean(value, s.segmentation);
      break;
    case PROP_POST_MESSAGES:
      g_value_set_boolean(value, s.post_messages);
      break;
    case PROP_STATS: {
      // The first frame initialises; the means are over the tracked frames after it.
      const double k = st.frames > 1 ? 1.0 / double(st.frames - 1) : 0.0;
      g_value_take_boxed(
          value,
          gst_structure_new(
              "application/x-ti-skeltrack-stats", "frames", G_TYPE_UINT64, st.frames, "tracked",
              G_TYPE_UINT64, st.tracked, "lost", G_TYPE_UINT64, st.lost, "recovered", G_TYPE_UINT64,
              st.recovered, "limbs-searched", G_TYPE_UINT64, st.limbs_searched, "state",
              G_TYPE_STRING, st.state.c_str(), "matched-fraction", G_TYPE_DOUBLE,
              st.matched_fraction, "rms-m", G_TYPE_DOUBLE, st.rms_m, "mean-ms", G_TYPE_DOUBLE,
              st.total_ms * k, "mean-subsample-ms", G_TYPE_DOUBLE, st.subsample_ms * k,
              "mean-correspondence-ms", G_TYPE_DOUBLE, st.correspondence_ms * k,
              "mean-hierarchical-ms", G_TYPE_DOUBLE, st.hierarchical_ms * k, "mean-global-ms",
              G_TYPE_DOUBLE, st.global_ms * k, "mean-limb-search-ms", G_TYPE_DOUBLE,
              st.limb_search_ms * k, "mean-recovery-ms", G_TYPE_DOUBLE, st.recovery_ms * k, "views",
              G_TYPE_UINT, st.views, nullptr));
      break;
    }
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
  }
  GST_OBJECT_UNLOCK(self);
}

static void ti_skel_track_finalize(GObject* object) {
  delete TI_SKEL_TRACK(object)->impl;
  G_OBJECT_CLASS(ti_skel_track_parent_class)->finalize(object);
}

static void ti_skel_track_class_init(TiSkelTrackClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti_skel_track_set_property;
  gobject_class->get_property = ti_skel_track_get_property;
  gobject_class->finalize = ti_skel_track_finalize;
  trans_class->start = ti_skel_track_start;
  trans_class->stop = ti_skel_track_stop;
  trans_class->transform_ip = ti_skel_track_transform_ip;
  trans_class->set_caps = ti_skel_track_set_caps;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto ready_only = ti::plugin::kReadyOnly;
  const auto playing = ti::plugin::kPlaying;
  g_object_class_install_property(
      gobject_class, PROP_SKELETON,
      g_param_spec_string("skeleton", "Skeleton",
                          "JSON skeleton file, or a BVH file whose hierarchy becomes the "
                          "skeleton (docs/skeleton-file.md); empty: the skeleton of the first "
                          "buffer's pose meta",
                          "", ready_only));
  g_object_class_install_property(
      gobject_class, PROP_INITIAL_POSE,
      g_param_spec_string("initial-pose", "Initial pose",
                          "JSON pose file with the skeleton's pose in the first frame "
                          "(docs/skeleton-file.md; needs skeleton); empty: the first buffer's "
                          "pose meta",
                          "", ready_only));
  g_object_class_install_property(
      gobject_class, PROP_VOXEL_SIZE,
      g_param_spec_double("voxel-size", "Voxel size",
                          "Edge in metres of the voxels the cloud is reduced to for fitting "
                          "(one point each)",
                          0.005, 0.2, kDefaults.voxel_m, ready_only));
  g_object_class_install_property(
      gobject_class, PROP_ITERATIONS,
      g_param_spec_int("iterations", "Iterations",
                       "Levenberg-Marquardt steps of the global fit per frame (after the "
                       "hierarchical fit)",
                       0, 100, kDefaults.global_iterations, ready_only));
  g_object_class_install_property(
      gobject_class, PROP_PREDICT,
      g_param_spec_boolean("predict", "Predict",
                           "Start each frame from the pose extrapolated from the last two good "
                           "ones (constant velocity); off: from the last good pose",
                           kDefaults.predict, ready_only));
  g_object_class_install_property(
      gobject_class, PROP_LIMB_SEARCH,
      g_param_spec_boolean("limb-search", "Limb search",
                           "Search for a limb that lost its points (a fast movement) in 48 "
                           "directions about its joint",
                           kDefaults.limb_search, ready_only));
  gst_type_mark_as_plugin_api(ti_skel_track_radii_get_type(), GstPluginAPIFlags(0));
  g_object_class_install_property(
      gobject_class, PROP_RADII,
      g_param_spec_enum("radii", "Radii",
                        "Where the links' radii come from: the skeleton's, or measured from the "
                        "first frame's cloud in the initial pose (docs/tracking.md); auto "
                        "measures them for a BVH skeleton, which has none",
                        ti_skel_track_radii_get_type(), kRadiiAuto, ready_only));
  ti::plugin::install_start_properties(gobject_class, PROP_START, PROP_CALIBRATION_POSE,
                                       "Where the first pose comes from");
  g_object_class_install_property(
      gobject_class, PROP_SEGMENTATION,
      g_param_spec_boolean("segmentation", "Segmentation",
                           "Attach the link of every point to the skeleton meta (for the "
                           "encoder)",
                           TRUE, playing));
  g_object_class_install_property(
      gobject_class, PROP_POST_MESSAGES,
      g_param_spec_boolean("post-messages", "Post messages",
                           "Post a ti-skeleton element message with the joint positions every "
                           "frame",
                           FALSE, playing));
  g_object_class_install_property(
      gobject_class, PROP_STATS,
      g_param_spec_boxed("stats", "Statistics",
                         "frames, tracked, lost, recovered, limbs-searched, state, "
                         "matched-fraction and rms-m (last frame), mean-ms and per stage "
                         "mean-subsample-ms, mean-correspondence-ms (part of the others), "
                         "mean-hierarchical-ms, mean-global-ms, mean-limb-search-ms, "
                         "mean-recovery-ms (CPU time of the streaming thread), views (cameras "
                         "of the input caps for the free-space term)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly));

  ti::gst::add_pad_template(element_class, "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
                            ti::gst::kCloudTemplateCaps);
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            ti::gst::kCloudTemplateCaps);
  gst_element_class_set_static_metadata(
      element_class, "Skeleton tracker", "Filter/Analyzer/Video",
      "Fits an articulated skeleton to every point cloud (articulated ICP) and attaches it "
      "as metadata",
      "The teleimmersion developers");
  GST_DEBUG_CATEGORY_INIT(ti_skel_track_debug, "tiskeltrack", 0, "skeleton tracking");
}

static void ti_skel_track_init(TiSkelTrack* self) {
  self->impl = new Impl();
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
}
