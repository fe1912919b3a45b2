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
#include "element_class.h"
#include "elements.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/skeleton_meta.h"
#include "gst/skeleton_source.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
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

ti::plugin::PropertyTable<Impl> properties;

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

static gboolean ti_skel_track_start(GstBaseTransform* trans) {
  auto* self = TI_SKEL_TRACK(trans);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  State st;
  if (!ti::plugin::load_start_files(GST_ELEMENT(self), s.skeleton_path, s.pose_path, st.files))
    return FALSE;
  self->impl->state = std::move(st);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = Stats{};
  }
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
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats.views = guint(st.views.size());
  }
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
  GstStructure* s = ti::gst::StructureBuilder("ti-skeleton")
                        .set("timestamp", guint64(running))
                        .set("state", fit.state.c_str())
                        .set("matched-fraction", double(fit.matched_fraction))
                        .set("rms-m", double(fit.rms_m))
                        .take();
  gst_structure_take_value(s, "link-names", &names);
  gst_structure_take_value(s, "joint-positions", &joints);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

// The fit of the first frame: the pose the tracker started from, every point matched.
static ti::gst::SkeletonFit start_fit(const State& st) {
  ti::gst::SkeletonFit fit;
  fit.pose = st.tracker->pose();
  fit.link_transforms = ti::core::forward_kinematics(*st.skeleton, fit.pose);
  fit.joint_positions_m = ti::core::joint_positions(*st.skeleton, fit.link_transforms);
  fit.matched_fraction = 1;
  return fit;
}

// The fit of a later frame: the tracker's result, with the per-point labels when asked for.
static ti::gst::SkeletonFit track_fit(State& st, const Settings& s, ti::skeleton::TrackResult r) {
  ti::gst::SkeletonFit fit;
  fit.pose = std::move(r.pose);
  fit.link_transforms = std::move(r.link_transforms);
  fit.joint_positions_m = std::move(r.joint_positions_m);
  fit.matched_fraction = r.stats.matched_fraction;
  fit.rms_m = r.stats.rms_m;
  if (s.segmentation) {
    auto labels = std::make_shared<std::vector<std::int8_t>>();
    st.tracker->last_labels(*labels);
    fit.labels = std::move(labels);
  }
  return fit;
}

// One frame in the statistics, under the object lock (the stats property reads them so).
static void count_frame(TiSkelTrack* self, ti::skeleton::TrackState state,
                        const ti::skeleton::FrameStats& frame, const ti::gst::SkeletonFit& fit) {
  const bool lost = state == ti::skeleton::TrackState::kLost;
  const ti::gst::ObjectLock lock(self);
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
}

static GstFlowReturn ti_skel_track_transform_ip(GstBaseTransform* trans, GstBuffer* buf) {
  auto* self = TI_SKEL_TRACK(trans);
  State& st = *self->impl->state;
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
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
      fit = start_fit(st);
    } else {
      ti::skeleton::TrackResult r = st.tracker->track(cloud, t_s);
      state = r.state;
      frame = r.stats;
      fit = track_fit(st, s, std::move(r));
    }
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, LIBRARY, FAILED, ("Tracking failed: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  fit.skeleton = st.skeleton;
  fit.state = ti::skeleton::state_name(state);
  if (state == ti::skeleton::TrackState::kLost)
    GST_DEBUG_OBJECT(self, "frame %" G_GUINT64_FORMAT " lost (%.0f %% matched, rms %.1f mm)",
                     st.frames, 100 * fit.matched_fraction, 1e3 * fit.rms_m);
  count_frame(self, state, frame, fit);

  if (s.post_messages)
    post_fit(self, fit,
             gst_segment_to_running_time(&trans->segment, GST_FORMAT_TIME, GST_BUFFER_PTS(buf)));
  ti::gst::add_skeleton_meta(buf, std::move(fit));
  return GST_FLOW_OK;
}

// Long as one piece: the vfunc table, then one spec per property, in the order gst-inspect lists.
static void ti_skel_track_class_init(TiSkelTrackClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiSkelTrack, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiSkelTrack, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiSkelTrack, &ti_skel_track_parent_class>;
  trans_class->start = ti_skel_track_start;
  trans_class->stop = ti_skel_track_stop;
  trans_class->transform_ip = ti_skel_track_transform_ip;
  trans_class->set_caps = ti_skel_track_set_caps;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto ready_only = ti::plugin::kReadyOnly;
  const auto playing = ti::plugin::kPlaying;
  properties.add(
      gobject_class,
      g_param_spec_string("skeleton", "Skeleton",
                          "JSON skeleton file, or a BVH file whose hierarchy becomes the "
                          "skeleton (docs/skeleton-file.md); empty: the skeleton of the first "
                          "buffer's pose meta",
                          "", ready_only),
      &Settings::skeleton_path, ti::plugin::EmptyString::kEmpty);
  properties.add(
      gobject_class,
      g_param_spec_string("initial-pose", "Initial pose",
                          "JSON pose file with the skeleton's pose in the first frame "
                          "(docs/skeleton-file.md; needs skeleton); empty: the first buffer's "
                          "pose meta",
                          "", ready_only),
      &Settings::pose_path, ti::plugin::EmptyString::kEmpty);
  properties.add(
      gobject_class,
      g_param_spec_double("voxel-size", "Voxel size",
                          "Edge in metres of the voxels the cloud is reduced to for fitting "
                          "(one point each)",
                          0.005, 0.2, kDefaults.voxel_m, ready_only),
      &Settings::voxel_m);
  properties.add(
      gobject_class,
      g_param_spec_int("iterations", "Iterations",
                       "Levenberg-Marquardt steps of the global fit per frame (after the "
                       "hierarchical fit)",
                       0, 100, kDefaults.global_iterations, ready_only),
      &Settings::iterations);
  properties.add(
      gobject_class,
      g_param_spec_boolean("predict", "Predict",
                           "Start each frame from the pose extrapolated from the last two good "
                           "ones (constant velocity); off: from the last good pose",
                           kDefaults.predict, ready_only),
      &Settings::predict);
  properties.add(
      gobject_class,
      g_param_spec_boolean("limb-search", "Limb search",
                           "Search for a limb that lost its points (a fast movement) in 48 "
                           "directions about its joint",
                           kDefaults.limb_search, ready_only),
      &Settings::limb_search);
  gst_type_mark_as_plugin_api(ti_skel_track_radii_get_type(), GstPluginAPIFlags(0));
  properties.add(
      gobject_class,
      g_param_spec_enum("radii", "Radii",
                        "Where the links' radii come from: the skeleton's, or measured from the "
                        "first frame's cloud in the initial pose (docs/tracking.md); auto "
                        "measures them for a BVH skeleton, which has none",
                        ti_skel_track_radii_get_type(), kRadiiAuto, ready_only),
      &Settings::radii);
  ti::plugin::install_start_properties(properties, gobject_class, &Settings::start,
                                       &Settings::calibration_pose,
                                       "Where the first pose comes from");
  properties.add(
      gobject_class,
      g_param_spec_boolean("segmentation", "Segmentation",
                           "Attach the link of every point to the skeleton meta (for the "
                           "encoder)",
                           TRUE, playing),
      &Settings::segmentation);
  properties.add(
      gobject_class,
      g_param_spec_boolean("post-messages", "Post messages",
                           "Post a ti-skeleton element message with the joint positions every "
                           "frame",
                           FALSE, playing),
      &Settings::post_messages);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "frames, tracked, lost, recovered, limbs-searched, state, "
                         "matched-fraction and rms-m (last frame), mean-ms and per stage "
                         "mean-subsample-ms, mean-correspondence-ms (part of the others), "
                         "mean-hierarchical-ms, mean-global-ms, mean-limb-search-ms, "
                         "mean-recovery-ms (CPU time of the streaming thread), views (cameras "
                         "of the input caps for the free-space term)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& st = impl.stats;
        // The first frame initialises; the means are over the tracked frames after it.
        const double k = st.frames > 1 ? 1.0 / double(st.frames - 1) : 0.0;
        g_value_take_boxed(value,
                           ti::gst::StructureBuilder("application/x-ti-skeltrack-stats")
                               .set("frames", guint64(st.frames))
                               .set("tracked", guint64(st.tracked))
                               .set("lost", guint64(st.lost))
                               .set("recovered", guint64(st.recovered))
                               .set("limbs-searched", guint64(st.limbs_searched))
                               .set("state", st.state.c_str())
                               .set("matched-fraction", double(st.matched_fraction))
                               .set("rms-m", double(st.rms_m))
                               .set("mean-ms", double(st.total_ms * k))
                               .set("mean-subsample-ms", double(st.subsample_ms * k))
                               .set("mean-correspondence-ms", double(st.correspondence_ms * k))
                               .set("mean-hierarchical-ms", double(st.hierarchical_ms * k))
                               .set("mean-global-ms", double(st.global_ms * k))
                               .set("mean-limb-search-ms", double(st.limb_search_ms * k))
                               .set("mean-recovery-ms", double(st.recovery_ms * k))
                               .set("views", guint(st.views))
                               .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kCloudTemplateCaps,
                               ti::gst::kCloudTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "Skeleton tracker", "Filter/Analyzer/Video",
      "Fits an articulated skeleton to every point cloud (articulated ICP) and attaches it "
      "as metadata");
  GST_DEBUG_CATEGORY_INIT(ti_skel_track_debug, "tiskeltrack", 0, "skeleton tracking");
}

static void ti_skel_track_init(TiSkelTrack* self) {
  self->impl = new Impl();
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
}
