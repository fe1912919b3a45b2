/**
 * SECTION:element-tiskelenc
 * @title: tiskelenc
 *
 * The skeleton codec's encoder: a performer's point cloud becomes the motion of a skeleton.
 *
 * A point cloud of a performer (application/x-ti-cloud) becomes the motion of an articulated
 * skeleton plus per-link residual maps (application/x-ti-skel; lib/codec/skel_codec.h, the
 * bitstream: docs/bitstream.md). A key frame carries the skeleton and every link's model as
 * cylindrical grid maps (a deflated occupancy mask, JPEG radii and colours;
 * #tiskelenc:grid-density, #tiskelenc:model-depth-step, #tiskelenc:model-radius-quality,
 * #tiskelenc:model-jpeg-quality, #tiskelenc:model-closing); a delta frame
 * (GST_BUFFER_FLAG_DELTA_UNIT) carries the pose, predicted from the frames before, and at
 * #tiskelenc:residual-level above 0 the new cloud minus the model on a grid of that share of
 * the model's cells (PNG radius residuals, JPEG colour residuals, a deflated occupancy mask).
 *
 * So that the decoded person converges to the surface rather than follow the capture's noise,
 * on noisy input (a measured noise of #tiskelenc:noise-threshold or more: titrinocular depth,
 * not true depth) each frame's radii are smoothed over #tiskelenc:smoothing cells and each
 * cell's radius and colour are filtered over time (#tiskelenc:residual-memory), and the radius
 * residuals' step is at least #tiskelenc:noisy-step times the noise (docs/bitstream.md, "What
 * the encoder sends").
 *
 * The skeleton's pose comes from the buffer's TiSkeletonMeta when an upstream tiskeltrack put
 * one there (its settings then rule the tracking); otherwise the element tracks the skeleton
 * itself with the tracker's defaults, starting like tiskeltrack from #tiskelenc:skeleton and
 * #tiskelenc:initial-pose, or from the first buffer's TiPoseMeta (tistudiosrc's true pose), or,
 * when there is neither (a real rig) or #tiskelenc:start is `calibration-pose`, from the performer
 * standing in a T-pose or an A-pose (#tiskelenc:calibration-pose; docs/tracking.md): until the
 * skeleton measured from the cloud fits, frames are dropped and a `ti-skelenc-waiting` message
 * (`reason`, `frames` dropped so far) says why, once a second.
 *
 * Key frames: the first, every #tiskelenc:key-frame-interval frames, and on request: a
 * force-key-unit event from upstream (downstream event) or downstream (upstream event, as a
 * depayloader sends on loss) makes the next frame a key frame, which is preceded by a downstream
 * force-key-unit event. A new skeleton in the meta (say, with re-measured radii) starts again
 * with a key frame too.
 *
 * Points that no link explains (loose clothes, hair, noise off the body) are by default coded
 * on the link whose cylinder surface is nearest, when within 15 cm (#tiskelenc:unexplained-points
 * nearest-link): they are part of what the viewer sees, and a link's grid holds them at no cost
 * where its own surface leaves cells empty. `drop` leaves them out.
 *
 * With #tiskelenc:bitrate above 0 the encoder holds that rate (kbit/s): every 1 s window of the
 * stream within 10 % of it, key frames included (lib/codec/rate_control.h). It chooses each delta
 * frame's residual level, JPEG quality and depth step, and each key frame's grid density and
 * model qualities (a key frame too large for its window is coded again at lower ones); the
 * properties for those are then its own. The frame rate comes from the caps or the timestamps. A
 * new bitrate while playing holds from the next second on.
 *
 * With #tiskelenc:post-messages (default on) every frame posts an element message "ti-skelenc"
 * with timestamp (running time), frame-number, key (boolean), bytes, ratio (15 bytes per input
 * point / bytes), bits-per-point, input-points, coded-points, pose-bytes, occupancy-bytes,
 * depth-bytes, colour-bytes, track-ms, encode-ms (CPU time) and state (the tracking state);
 * delta frames also have residual-level, jpeg-quality and depth-step (the settings coded with);
 * key frames model-noise-mm (the input's noise as the encoder measured it), model-cells (the
 * cells of the model's surface), grid-density, model-radius-quality and model-jpeg-quality. With
 * a bitrate: target-kbps, rate-kbps (the last second's, this frame included), budget-bytes (the
 * frame's budget) and rung (of the controller's ladder).
 *
 * ## Example launch lines
 *
 * PLY clouds of a real capture coded at residual level 25 %, decoded and shown:
 * |[
 * gst-launch-1.0 multifilesrc location=cloud-%04d.ply caps=application/x-ply ! tiplydec ! \
 *     tiskelenc skeleton=actor.json initial-pose=first.json residual-level=25 ! \
 *     tiskeldec ! tirender ! videoconvert ! autovideosink
 * ]|
 *
 * The same clouds at 15 frames/s held at 1000 kbit/s and sent over RTP:
 * |[
 * gst-launch-1.0 multifilesrc location=cloud-%04d.ply caps="application/x-ply,framerate=15/1" ! \
 *     tiplydec ! tiskelenc skeleton=actor.json initial-pose=first.json bitrate=1000 ! \
 *     rtptiskelpay ! udpsink host=127.0.0.1 port=5000
 * ]|
 *
 * See also: #tiskeldec, #tiskeltrack, #rtptiskelpay, #tifuse
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "codec/rate_control.h"
#include "codec/skel_codec.h"
#include "core/cpu_time.h"
#include "element_class.h"
#include "elements.h"
#include "encoder_properties.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/meta_copy.h"
#include "gst/object_lock.h"
#include "gst/skeleton_meta.h"
#include "gst/skeleton_source.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"
#include "start_properties.h"
#include "ti-enums.h"
#include "ticodecenums.h"
#include "tiskeletonenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_skel_enc_debug);
#define GST_CAT_DEFAULT ti_skel_enc_debug

#define TI_TYPE_SKEL_ENC (ti_skel_enc_get_type())
G_DECLARE_FINAL_TYPE(TiSkelEnc, ti_skel_enc, TI, SKEL_ENC, GstBaseTransform)

namespace {

const ti::codec::SkelEncoderOptions kDefaults{};
constexpr guint kDefaultKeyInterval = 150;

struct Settings {
  ti::codec::SkelEncoderOptions options;  // but `unexplained`, which is the enum below
  guint key_interval = kDefaultKeyInterval;
  guint bitrate_kbps = 0;  // 0: no rate control
  TiUnexplainedPoints unexplained = TI_UNEXPLAINED_NEAREST_LINK;
  std::string skeleton_path, pose_path;
  TiStartMode start = TI_START_AUTO;
  TiCalibrationPose calibration_pose = TI_CALIBRATION_POSE_ANY;
  bool post_messages = true;
};

struct Stats {
  guint64 frames = 0, key_frames = 0, bytes_in = 0, bytes_out = 0, points = 0;
  GstClockTime first_pts = GST_CLOCK_TIME_NONE, last_pts = GST_CLOCK_TIME_NONE;
  double encode_ms = 0, track_ms = 0;  // totals
};

struct State {
  ti::gst::SkeletonFiles files;
  std::unique_ptr<ti::skeleton::ArticulatedTracker> tracker;  // when there is no meta
  std::vector<ti::core::Camera> views;  // of the input caps (tifuse's), for the free-space term
  std::unique_ptr<ti::codec::SkelEncoder> encoder;
  std::unique_ptr<ti::codec::RateController> rate;  // with a bitrate
  double fps = 0;                                   // of the input caps (0: unknown)
  GstClockTime last_pts = GST_CLOCK_TIME_NONE;
  double interval_s = 0;                               // between the last two frames' PTS
  bool warned_rate = false;                            // a key frame did not fit the bitrate
  std::shared_ptr<const ti::core::Skeleton> skeleton;  // the meta's the encoder was made for
  std::vector<std::uint8_t> frame;
  guint64 frames = 0, since_key = 0;
  ti::gst::StartWait wait;  // for the calibration pose
  // A force-key-unit request waiting for the next frame.
  bool key_requested = false, all_headers = false;
  guint key_count = 0;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  // A request arrives on either pad, from any thread: guarded by the object lock, moved into
  // the state by the streaming thread.
  bool key_requested = false, all_headers = false;
  guint key_count = 0;
  std::optional<State> state;  // streaming thread (and start / stop)
};

ti::plugin::PropertyTable<Impl> properties;

ti::codec::SkelEncoderOptions to_options(const Settings& s) {
  ti::codec::SkelEncoderOptions o = s.options;
  o.unexplained = s.unexplained == TI_UNEXPLAINED_DROP ? ti::codec::UnexplainedPoints::kDrop
                                                       : ti::codec::UnexplainedPoints::kNearestLink;
  return o;
}

}  // namespace

struct _TiSkelEnc {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiSkelEnc, ti_skel_enc, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tiskelenc, "tiskelenc", GST_RANK_NONE, TI_TYPE_SKEL_ENC)

static gboolean ti_skel_enc_start(GstBaseTransform* trans) {
  auto* self = TI_SKEL_ENC(trans);
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  State st;
  if (!ti::plugin::load_start_files(GST_ELEMENT(self), s.skeleton_path, s.pose_path, st.files))
    return FALSE;
  self->impl->state = std::move(st);
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = Stats{};
    self->impl->key_requested = false;
  }
  return TRUE;
}

static gboolean ti_skel_enc_stop(GstBaseTransform* trans) {
  auto* self = TI_SKEL_ENC(trans);
  const Stats s = ti::gst::locked_copy(self, self->impl->stats);
  if (s.frames)
    GST_INFO_OBJECT(self,
                    "%" G_GUINT64_FORMAT " frames (%" G_GUINT64_FORMAT " key), %" G_GUINT64_FORMAT
                    " -> %" G_GUINT64_FORMAT
                    " bytes (ratio %.1f), %.2f ms tracking and %.2f ms "
                    "coding per frame",
                    s.frames, s.key_frames, s.bytes_in, s.bytes_out,
                    s.bytes_out ? double(s.bytes_in) / double(s.bytes_out) : 0.0,
                    s.track_ms / double(s.frames), s.encode_ms / double(s.frames));
  self->impl->state.reset();
  return TRUE;
}

// A force-key-unit event, downstream on the sink pad or upstream on the src pad: the next
// frame becomes a key frame, and the event is used up (a new one goes out with the key frame).
static bool take_key_unit_request(TiSkelEnc* self, GstEvent* event) {
  if (!gst_video_event_is_force_key_unit(event))
    return false;
  gboolean all_headers = FALSE;
  guint count = 0;
  const bool from_upstream = GST_EVENT_TYPE(event) == GST_EVENT_CUSTOM_DOWNSTREAM;
  if (from_upstream)
    gst_video_event_parse_downstream_force_key_unit(event, nullptr, nullptr, nullptr, &all_headers,
                                                    &count);
  else
    gst_video_event_parse_upstream_force_key_unit(event, nullptr, &all_headers, &count);
  GST_DEBUG_OBJECT(self, "key frame requested from %s", from_upstream ? "upstream" : "downstream");
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->key_requested = true;
    self->impl->all_headers = self->impl->all_headers || all_headers;
    self->impl->key_count = count;
  }
  gst_event_unref(event);
  return true;
}

static gboolean ti_skel_enc_sink_event(GstBaseTransform* trans, GstEvent* event) {
  return take_key_unit_request(TI_SKEL_ENC(trans), event) ||
         GST_BASE_TRANSFORM_CLASS(ti_skel_enc_parent_class)->sink_event(trans, event);
}

static gboolean ti_skel_enc_src_event(GstBaseTransform* trans, GstEvent* event) {
  return take_key_unit_request(TI_SKEL_ENC(trans), event) ||
         GST_BASE_TRANSFORM_CLASS(ti_skel_enc_parent_class)->src_event(trans, event);
}

static GstFlowReturn ti_skel_enc_prepare_output_buffer(GstBaseTransform*, GstBuffer* input,
                                                       GstBuffer** outbuf) {
  // The frame's memory is appended by transform(), once its size is known; of the input's
  // flags only DISCONT carries over (a cloud's GAP or DROPPABLE would make a delta frame look
  // skippable, which breaks the chain).
  *outbuf = gst_buffer_new();
  gst_buffer_copy_into(*outbuf, input, GST_BUFFER_COPY_TIMESTAMPS, 0, static_cast<gsize>(-1));
  if (GST_BUFFER_FLAG_IS_SET(input, GST_BUFFER_FLAG_DISCONT))
    GST_BUFFER_FLAG_SET(*outbuf, GST_BUFFER_FLAG_DISCONT);
  return GST_FLOW_OK;
}

// The cameras of the input's `views` (tifuse's caps), for our own tracker's free-space term.
static gboolean ti_skel_enc_set_caps(GstBaseTransform* trans, GstCaps* incaps, GstCaps*) {
  auto* self = TI_SKEL_ENC(trans);
  if (!self->impl->state)
    return TRUE;
  State& st = *self->impl->state;
  gint num = 0, den = 0;
  if (gst_structure_get_fraction(gst_caps_get_structure(incaps, 0), "framerate", &num, &den) &&
      num > 0 && den > 0)
    st.fps = double(num) / den;
  return ti::gst::take_cloud_views(GST_ELEMENT(self), incaps, st.views, st.tracker.get());
}

enum class PoseOutcome { kPose, kWaiting, kError };

// The pose of this frame: the upstream tracker's (meta) or our own tracker's; kWaiting while the
// performer is not yet seen in the calibration pose.
static PoseOutcome frame_pose(TiSkelEnc* self, State& st, const Settings& s, GstBuffer* buf,
                              const ti::core::PointCloud& cloud, double t_s, ti::core::Pose& pose,
                              std::shared_ptr<const ti::core::Skeleton>& skeleton,
                              std::string& state) {
  if (const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(buf);
      fit && fit->skeleton && !st.tracker) {
    pose = fit->pose;
    skeleton = fit->skeleton;
    state = fit->state;
    return PoseOutcome::kPose;
  }
  if (!st.tracker) {
    std::optional<ti::gst::FirstPose> start;
    try {
      start = ti::gst::first_pose_or_wait(GST_ELEMENT(self), "ti-skelenc-waiting", st.wait,
                                          st.files, buf, cloud, t_s, ti::gst::StartMode(s.start),
                                          ti::skeleton::StartPose(s.calibration_pose));
    } catch (const std::exception& e) {
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("%s", e.what()),
                        ("no TiSkeletonMeta on the buffer either (tiskeltrack upstream)"));
      return PoseOutcome::kError;
    }
    if (!start)
      return PoseOutcome::kWaiting;
    ti::gst::FirstPose& first = *start;
    st.tracker = ti::gst::start_tracker(first, cloud, t_s, {}, ti::gst::RadiiSource::kAuto,
                                        st.files.bvh, st.views);
    GST_INFO_OBJECT(self, "tracking %d links myself", first.skeleton->size());
    pose = first.pose;
    skeleton = first.skeleton;
    state = "tracking";
    return PoseOutcome::kPose;
  }
  const ti::skeleton::TrackResult r = st.tracker->track(cloud, t_s);
  pose = r.pose;
  skeleton = nullptr;
  state = ti::skeleton::state_name(r.state);
  return PoseOutcome::kPose;
}

static void post_stats(TiSkelEnc* self, const ti::codec::SkelEncodeStats& s, double track_ms,
                       const std::string& state, GstClockTime running,
                       const ti::codec::SkelEncoderOptions& options,
                       const ti::codec::RateDecision* rate) {
  const double raw = double(ti::codec::raw_cloud_bytes(s.input_points));
  GstStructure* m =
      ti::gst::StructureBuilder("ti-skelenc")
          .set("timestamp", guint64(running))
          .set("frame-number", guint(s.frame_number))
          .set("key", bool(gboolean(s.key)))
          .set("bytes", guint64(s.bytes))
          .set("ratio", double(s.bytes ? raw / double(s.bytes) : 0.0))
          .set("bits-per-point",
               double(s.input_points ? 8.0 * double(s.bytes) / double(s.input_points) : 0.0))
          .set("input-points", guint64(s.input_points))
          .set("coded-points", guint64(s.coded_points))
          .set("pose-bytes", guint64(s.pose_bytes))
          .set("occupancy-bytes", guint64(s.occupancy_bytes))
          .set("depth-bytes", guint64(s.depth_bytes))
          .set("colour-bytes", guint64(s.colour_bytes))
          .set("track-ms", double(track_ms))
          .set("encode-ms", double(s.cpu_ms))
          .set("state", state.c_str())
          .take();
  if (s.key)
    ti::gst::Fields(m)
        .set("model-noise-mm", double(s.model_noise_mm))
        .set("model-cells", guint64(s.model_cells))
        .set("grid-density", double(options.grid_density))
        .set("model-radius-quality", gint(options.model_radius_quality))
        .set("model-jpeg-quality", gint(options.model_jpeg_quality));
  else
    ti::gst::Fields(m)
        .set("residual-level", gint(s.residual_level))
        .set("jpeg-quality", gint(options.jpeg_quality))
        .set("depth-step", double(options.depth_step_mm));
  if (rate)
    ti::gst::Fields(m)
        .set("target-kbps", double(rate->target_kbps))
        .set("rate-kbps", double(rate->window_kbps))
        .set("budget-bytes", double(rate->budget_bytes))
        .set("rung", gint(rate->rung));
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), m));
}

// A force-key-unit request from either pad, moved into the state for this frame (the events
// come from any thread, under the object lock).
static void take_pending_key_request(TiSkelEnc* self, State& st) {
  const ti::gst::ObjectLock lock(self);
  if (self->impl->key_requested) {
    st.key_requested = true;
    st.all_headers = st.all_headers || self->impl->all_headers;
    st.key_count = self->impl->key_count;
    self->impl->key_requested = false;
    self->impl->all_headers = false;
  }
}

// The input's cloud; false, with an error posted, when the buffer holds none.
static bool read_cloud(TiSkelEnc* self, GstBuffer* inbuf, ti::core::PointCloud& cloud) {
  try {
    cloud = ti::gst::cloud_from_buffer(inbuf);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, DECODE, ("Bad cloud buffer: %s", e.what()), (nullptr));
    return false;
  }
  return true;
}

// The encoder for this frame's skeleton (the meta's, or our own tracker's when there is none):
// the one before, with the properties' options unless a bitrate rules them, or a new one.
static void use_encoder_for(TiSkelEnc* self, State& st, const Settings& s,
                            const std::shared_ptr<const ti::core::Skeleton>& skeleton,
                            const ti::codec::SkelEncoderOptions& options) {
  if (skeleton && st.skeleton && skeleton != st.skeleton && *skeleton == *st.skeleton)
    st.skeleton = skeleton;  // the same skeleton in a new shared copy
  if (skeleton && st.encoder && skeleton != st.skeleton) {
    // Another skeleton (say, re-measured radii): a new encoder, whose first frame is a key
    // frame carrying it.
    GST_INFO_OBJECT(self, "the skeleton changed: starting again with a key frame");
    st.encoder.reset();
  }
  if (!st.encoder) {
    st.encoder = std::make_unique<ti::codec::SkelEncoder>(
        skeleton ? *skeleton : st.tracker->skeleton(), options);
    if (st.frames == 0 && st.wait.waited > 0)  // frame numbers count the input's frames
      st.encoder->set_next_frame_number(std::uint32_t(st.wait.waited));
    if (skeleton)
      st.skeleton = skeleton;
  } else if (s.bitrate_kbps == 0) {
    st.encoder->set_options(options);
  }
}

namespace {

// What encode_frame made of a frame besides its bytes (State::frame).
struct CodedFrame {
  ti::codec::SkelEncodeStats stats;
  ti::codec::RateDecision decision;  // with a bitrate (rated)
  bool rated = false;
  double track_ms = 0;
  std::string state;  // the tracking state
};

}  // namespace

// The frame coded at the bitrate: the rate controller (made, or told a new bitrate or frame
// rate) chooses the settings; a warning, once, when even a key frame's lowest overflow it.
static void encode_at_bitrate(TiSkelEnc* self, State& st, const Settings& s,
                              const ti::codec::SkelEncoderOptions& options,
                              const ti::core::PointCloud& cloud, const ti::core::Pose& pose,
                              bool key, CodedFrame& coded) {
  // The frame rate: the caps', else the input's timestamps', else 15.
  ti::codec::RateControlOptions ro;
  ro.bitrate_kbps = s.bitrate_kbps;
  ro.fps = st.fps > 0 ? st.fps : st.interval_s > 0 ? 1 / st.interval_s : 15;
  if (!st.rate)
    st.rate = std::make_unique<ti::codec::RateController>(ro);
  else if (ro.bitrate_kbps != st.rate->options().bitrate_kbps ||
           std::abs(ro.fps - st.rate->options().fps) > 1e-6 * ro.fps)
    st.rate->set_options(ro);
  const int to_key = s.key_interval > 0 ? int(s.key_interval) -
                                              int(std::min<guint64>(st.since_key, s.key_interval))
                                        : -1;
  ti::codec::encode_at_rate(*st.encoder, *st.rate, options, cloud, pose, key, to_key, st.frame,
                            coded.stats, coded.decision);
  coded.rated = true;
  if (coded.stats.key && double(st.frame.size()) > coded.decision.budget_bytes && !st.warned_rate) {
    // Even the smallest key frame settings overflow the second: the target is too low.
    st.warned_rate = true;
    GST_ELEMENT_WARNING(self, STREAM, ENCODE,
                        ("bitrate %u kbit/s is too low: a key frame of %zu bytes at the "
                         "lowest settings exceeds what a second may hold around it (%.0f)",
                         s.bitrate_kbps, st.frame.size(), coded.decision.budget_bytes),
                        ("the stream runs above the bitrate around key frames"));
  }
}

// The frame's pose, then the frame coded into State::frame, at the bitrate or at the properties'
// settings. GST_BASE_TRANSFORM_FLOW_DROPPED while waiting for the calibration pose.
static GstFlowReturn encode_frame(TiSkelEnc* self, State& st, const Settings& s, GstBuffer* inbuf,
                                  const ti::core::PointCloud& cloud, double t_s,
                                  CodedFrame& coded) {
  try {
    ti::core::Pose pose;
    std::shared_ptr<const ti::core::Skeleton> skeleton;
    const double t0 = ti::core::thread_cpu_ms();
    switch (frame_pose(self, st, s, inbuf, cloud, t_s, pose, skeleton, coded.state)) {
      case PoseOutcome::kError:
        return GST_FLOW_ERROR;
      case PoseOutcome::kWaiting:
        return GST_BASE_TRANSFORM_FLOW_DROPPED;
      case PoseOutcome::kPose:
        break;
    }
    coded.track_ms = ti::core::thread_cpu_ms() - t0;
    const ti::codec::SkelEncoderOptions options = to_options(s);
    use_encoder_for(self, st, s, skeleton, options);
    const bool key = st.key_requested || (s.key_interval > 0 && st.since_key >= s.key_interval);
    if (s.bitrate_kbps > 0)
      encode_at_bitrate(self, st, s, options, cloud, pose, key, coded);
    else
      st.encoder->encode(cloud, pose, key, st.frame, &coded.stats);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, ENCODE, ("Cannot encode the frame: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  return GST_FLOW_OK;
}

// Tells downstream (a payloader, a muxer) that the requested key frame follows; the request is
// answered.
static void announce_key_frame(GstBaseTransform* trans, State& st, GstClockTime pts,
                               GstClockTime running) {
  const GstClockTime stream_time =
      gst_segment_to_stream_time(&trans->segment, GST_FORMAT_TIME, pts);
  gst_pad_push_event(GST_BASE_TRANSFORM_SRC_PAD(trans),
                     gst_video_event_new_downstream_force_key_unit(pts, stream_time, running,
                                                                   st.all_headers, st.key_count));
  st.key_requested = false;
  st.all_headers = false;
}

// The coded frame into the output buffer: a copy of its bytes, its frame number as the offset,
// DELTA_UNIT on delta frames.
static void fill_output(GstBuffer* outbuf, const std::vector<std::uint8_t>& frame,
                        const ti::codec::SkelEncodeStats& stats) {
  const gsize size = frame.size();
  void* data = g_memdup2(frame.data(), size);
  gst_buffer_append_memory(
      outbuf, gst_memory_new_wrapped(GstMemoryFlags(0), data, size, 0, size, data, g_free));
  GST_BUFFER_OFFSET(outbuf) = stats.frame_number;
  GST_BUFFER_OFFSET_END(outbuf) = GST_BUFFER_OFFSET_NONE;
  if (stats.key)
    GST_BUFFER_FLAG_UNSET(outbuf, GST_BUFFER_FLAG_DELTA_UNIT);
  else
    GST_BUFFER_FLAG_SET(outbuf, GST_BUFFER_FLAG_DELTA_UNIT);
}

// One frame in the statistics, under the object lock (the stats property reads them so).
static void count_frame(TiSkelEnc* self, const ti::codec::SkelEncodeStats& stats, gsize size,
                        double track_ms, GstClockTime pts) {
  const ti::gst::ObjectLock lock(self);
  Stats& t = self->impl->stats;
  ++t.frames;
  t.key_frames += stats.key;
  t.bytes_in += ti::codec::raw_cloud_bytes(stats.input_points);
  t.bytes_out += size;
  t.points += stats.input_points;
  t.encode_ms += stats.cpu_ms;
  t.track_ms += track_ms;
  if (GST_CLOCK_TIME_IS_VALID(pts)) {
    if (!GST_CLOCK_TIME_IS_VALID(t.first_pts))
      t.first_pts = pts;
    t.last_pts = pts;
  }
}

static GstFlowReturn ti_skel_enc_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                           GstBuffer* outbuf) {
  auto* self = TI_SKEL_ENC(trans);
  State& st = *self->impl->state;
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  take_pending_key_request(self, st);

  ti::core::PointCloud cloud;
  if (!read_cloud(self, inbuf, cloud))
    return GST_FLOW_ERROR;
  const GstClockTime pts = GST_BUFFER_PTS(inbuf);
  const double t_s =
      GST_CLOCK_TIME_IS_VALID(pts) ? double(pts) / GST_SECOND : double(st.frames) / 15.0;
  if (GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(st.last_pts) && pts > st.last_pts)
    st.interval_s = double(pts - st.last_pts) / GST_SECOND;
  st.last_pts = pts;

  CodedFrame coded;
  if (const GstFlowReturn ret = encode_frame(self, st, s, inbuf, cloud, t_s, coded);
      ret != GST_FLOW_OK)
    return ret;
  const ti::codec::SkelEncodeStats& stats = coded.stats;
  ++st.frames;
  st.since_key = stats.key ? 1 : st.since_key + 1;
  const GstClockTime running = gst_segment_to_running_time(&trans->segment, GST_FORMAT_TIME, pts);
  if (stats.key && st.key_requested)
    announce_key_frame(trans, st, pts, running);
  fill_output(outbuf, st.frame, stats);
  count_frame(self, stats, st.frame.size(), coded.track_ms, pts);
  GST_LOG_OBJECT(self, "frame %u (%s): %" G_GSIZE_FORMAT " bytes, %zu points", stats.frame_number,
                 stats.key ? "key" : "delta", st.frame.size(), stats.input_points);
  if (s.post_messages)
    post_stats(self, stats, coded.track_ms, coded.state, running, st.encoder->options(),
               coded.rated ? &coded.decision : nullptr);
  return GST_FLOW_OK;
}

// The stats property's value (read under the object lock): the totals, their ratios and means.
static void stats_value(const Impl& impl, GValue* value) {
  const Stats& t = impl.stats;
  const double k = t.frames ? 1.0 / double(t.frames) : 0.0;
  // The mean rate over the stream's time (its frames' span plus one frame).
  double kbps = 0;
  if (t.frames > 1 && GST_CLOCK_TIME_IS_VALID(t.first_pts) && t.last_pts > t.first_pts) {
    const double span = double(t.last_pts - t.first_pts) / GST_SECOND;
    kbps = double(t.bytes_out) * 8 / 1000 / (span * double(t.frames) / double(t.frames - 1));
  }
  g_value_take_boxed(
      value, ti::gst::StructureBuilder("application/x-ti-skelenc-stats")
                 .set("frames", guint64(t.frames))
                 .set("key-frames", guint64(t.key_frames))
                 .set("bytes-in", guint64(t.bytes_in))
                 .set("bytes-out", guint64(t.bytes_out))
                 .set("ratio", double(t.bytes_out ? double(t.bytes_in) / double(t.bytes_out) : 0.0))
                 .set("bits-per-point",
                      double(t.points ? 8.0 * double(t.bytes_out) / double(t.points) : 0.0))
                 .set("mean-track-ms", double(t.track_ms * k))
                 .set("mean-encode-ms", double(t.encode_ms * k))
                 .set("bitrate-kbps", double(kbps))
                 .take());
}

static void ti_skel_enc_class_init(TiSkelEncClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiSkelEnc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiSkelEnc, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiSkelEnc, &ti_skel_enc_parent_class>;
  trans_class->start = ti_skel_enc_start;
  trans_class->stop = ti_skel_enc_stop;
  trans_class->sink_event = ti_skel_enc_sink_event;
  trans_class->src_event = ti_skel_enc_src_event;
  trans_class->transform_caps =
      ti::plugin::transform_media_type<ti::gst::kCloudMediaType, ti::gst::kSkelMediaType>;
  trans_class->set_caps = ti_skel_enc_set_caps;
  trans_class->prepare_output_buffer = ti_skel_enc_prepare_output_buffer;
  trans_class->transform = ti_skel_enc_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto ready_only = ti::plugin::kReadyOnly;
  const auto playing = ti::plugin::kPlaying;
  ti::plugin::install_encoder_properties(properties, gobject_class, &Settings::options,
                                         &Settings::key_interval, &Settings::bitrate_kbps,
                                         &Settings::unexplained, kDefaultKeyInterval);
  properties.add(
      gobject_class,
      g_param_spec_string("skeleton", "Skeleton",
                          "When the buffers carry no skeleton meta: JSON skeleton file or BVH "
                          "file (docs/skeleton-file.md); empty: the first buffer's pose meta",
                          "", ready_only),
      &Settings::skeleton_path, ti::plugin::EmptyString::kEmpty);
  properties.add(
      gobject_class,
      g_param_spec_string("initial-pose", "Initial pose",
                          "JSON pose file with the skeleton's pose in the first frame (needs "
                          "skeleton); empty: the first buffer's pose meta, or the calibration pose",
                          "", ready_only),
      &Settings::pose_path, ti::plugin::EmptyString::kEmpty);
  ti::plugin::install_start_properties(
      properties, gobject_class, &Settings::start, &Settings::calibration_pose,
      "Where the first pose comes from without an upstream tiskeltrack");
  properties.add(gobject_class,
                 g_param_spec_boolean("post-messages", "Post messages",
                                      "Post a ti-skelenc element message with the frame's figures",
                                      TRUE, playing),
                 &Settings::post_messages);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames, key-frames, bytes-in (15 bytes "
                         "per point), bytes-out, ratio, bits-per-point, mean-track-ms and "
                         "mean-encode-ms (CPU time of the streaming thread per frame), "
                         "bitrate-kbps (bytes-out over the frames' time)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      stats_value);

  ti::plugin::add_sink_and_src(element_class, ti::gst::kCloudTemplateCaps,
                               ti::gst::kSkelTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "Skeleton codec encoder", "Codec/Encoder/Video",
      "Codes a performer's point cloud as the motion of a tracked skeleton plus per-link "
      "residual maps (PNG, JPEG)");
  GST_DEBUG_CATEGORY_INIT(ti_skel_enc_debug, "tiskelenc", 0, "skeleton codec encoder");
}

static void ti_skel_enc_init(TiSkelEnc* self) {
  self->impl = new Impl();
}
