/**
 * SECTION:element-tiskeldec
 * @title: tiskeldec
 *
 * The skeleton codec's decoder: application/x-ti-skel frames from tiskelenc become point clouds.
 *
 * The output is application/x-ti-cloud (lib/codec/skel_codec.h; the bitstream:
 * docs/bitstream.md): each link's grid cells, at the radius and colour that the key frame and the
 * residuals since give them, moved by the decoded pose. Every cloud carries the decoded skeleton
 * as a TiSkeletonMeta (skeleton, pose, link transforms, joint positions; state "decoded"), so
 * that tirender can draw it.
 *
 * The decoder needs nothing but the stream, and it starts at a key frame: delta frames before the
 * first key frame, or after a lost or refused frame (a gap in the frame numbers), are dropped,
 * and an upstream force-key-unit event asks the encoder (or, through a depayloader and RTCP, the
 * remote encoder) for a key frame, again every 30 dropped frames while none comes. The first
 * cloud after dropped frames carries GST_BUFFER_FLAG_DISCONT. A truncated or corrupt frame (its
 * CRC, or anything it says that does not hold) is dropped with a warning naming the problem (at
 * most one a second, with the count of those it stands for); after #tiskeldec:max-errors such
 * frames in a row the element stops with an error. A network receiver sets max-errors=-1: anyone
 * can send it corrupt frames, and it must not give up on its sender for them. Config frames (the
 * stream's skeleton alone, which rtptiskeldepay passes on) are checked and make no cloud.
 * Each cloud's buffer offset (GST_BUFFER_OFFSET) is the frame number of the frame it was decoded
 * from, so that a receiver can tell which of the sender's frames it shows.
 *
 * Each shown grid cell becomes #tiskeldec:upsample x #tiskeldec:upsample points (default 2 x 2),
 * so that the surface has no gaps where the grid is coarser than the capture; 1 gives one point
 * per cell, as the browser viewer draws by default (docs/viewer.md).
 *
 * With #tiskeldec:post-messages every decoded frame posts an element message "ti-skeldec" with
 * timestamp (running time), frame-number, key (boolean), residual-level, bytes, points,
 * decode-ms (CPU time), and the posed skeleton: links (an array of the link names) and joints
 * (an array of 3 doubles per link, its joint's x, y, z in metres, world frame).
 *
 * ## Example launch lines
 *
 * The studio's performer (one of the twelve clusters) coded, decoded and shown with its skeleton:
 * |[
 * gst-launch-1.0 tifuse name=f ! tiskelenc ! tiskeldec ! tirender show-skeleton=true ! \
 *     videoconvert ! autovideosink  tistudiosrc cluster=0 output=rgbd ! queue ! f.sink_0
 * ]|
 *
 * A coded recording (pipelines/replay-session.sh) decoded into PLY files:
 * |[
 * gst-launch-1.0 filesrc location=session.gdp ! gdpdepay ! tiskeldec ! tiplyenc ! \
 *     multifilesink location=cloud-%04d.ply
 * ]|
 *
 * See also: #tiskelenc, #rtptiskeldepay, #tirender, #ticompare
 */
#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <exception>
#include <optional>
#include <string>

#include "codec/skel_codec.h"
#include "core/cpu_time.h"
#include "core/rate_limit.h"
#include "element_class.h"
#include "elements.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/scoped_map.h"
#include "gst/skeleton_meta.h"
#include "gst/structure_builder.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_skel_dec_debug);
#define GST_CAT_DEFAULT ti_skel_dec_debug

#define TI_TYPE_SKEL_DEC (ti_skel_dec_get_type())
G_DECLARE_FINAL_TYPE(TiSkelDec, ti_skel_dec, TI, SKEL_DEC, GstBaseTransform)

namespace {

constexpr int kDefaultMaxErrors = 10;
constexpr int kAskAgain = 30;  // frames dropped before a key frame is requested again

constexpr int kDefaultUpsample = 2;

struct Settings {
  int max_errors = kDefaultMaxErrors;
  bool post_messages = false;
  int upsample = kDefaultUpsample;
};

struct Stats {
  guint64 frames = 0, key_frames = 0, config_frames = 0, waiting = 0, corrupt = 0, bytes = 0,
          points = 0;
  double decode_ms = 0;
};

struct State {
  ti::codec::SkelDecoder decoder;
  ti::codec::SkelDecodedFrame frame;
  int errors_in_row = 0;
  bool asked_for_key = false;  // since the last decoded frame
  int dropped_since_ask = 0;   // frames dropped since the last request
  bool discont = false;        // frames were dropped before the next output
  ti::core::RateLimiter<1> warnings;
};

struct Impl {
  Settings settings;  // guarded by the object lock
  Stats stats;        // guarded by the object lock
  std::optional<State> state;
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiSkelDec {
  GstBaseTransform parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiSkelDec, ti_skel_dec, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE(tiskeldec, "tiskeldec", GST_RANK_NONE, TI_TYPE_SKEL_DEC)

static gboolean ti_skel_dec_start(GstBaseTransform* trans) {
  auto* self = TI_SKEL_DEC(trans);
  self->impl->state.emplace();
  int upsample;
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->stats = Stats{};
    upsample = self->impl->settings.upsample;
  }
  ti::codec::SkelDecoderOptions options = self->impl->state->decoder.options();
  options.upsample = upsample;
  self->impl->state->decoder.set_options(options);
  return TRUE;
}

static gboolean ti_skel_dec_stop(GstBaseTransform* trans) {
  auto* self = TI_SKEL_DEC(trans);
  const Stats s = ti::gst::locked_copy(self, self->impl->stats);
  GST_INFO_OBJECT(self,
                  "%" G_GUINT64_FORMAT " frames decoded (%" G_GUINT64_FORMAT
                  " key), %" G_GUINT64_FORMAT " waiting for a key frame, %" G_GUINT64_FORMAT
                  " corrupt",
                  s.frames, s.key_frames, s.waiting, s.corrupt);
  self->impl->state.reset();
  return TRUE;
}

static gboolean ti_skel_dec_sink_event(GstBaseTransform* trans, GstEvent* event) {
  auto* self = TI_SKEL_DEC(trans);
  if (GST_EVENT_TYPE(event) == GST_EVENT_FLUSH_STOP && self->impl->state) {
    State& st = *self->impl->state;
    st.decoder.reset();  // after a seek, start again at a key frame
    st.errors_in_row = 0;
    st.asked_for_key = false;
    st.dropped_since_ask = 0;
  }
  return GST_BASE_TRANSFORM_CLASS(ti_skel_dec_parent_class)->sink_event(trans, event);
}

static GstFlowReturn ti_skel_dec_prepare_output_buffer(GstBaseTransform*, GstBuffer* input,
                                                       GstBuffer** outbuf) {
  // The cloud's memory is appended by transform() (a dropped frame leaves this one unused).
  // Timestamps only: every cloud stands alone, whatever the frame's flags.
  *outbuf = gst_buffer_new();
  gst_buffer_copy_into(*outbuf, input, GST_BUFFER_COPY_TIMESTAMPS, 0, static_cast<gsize>(-1));
  return GST_FLOW_OK;
}

// Asks once per gap; again every kAskAgain dropped frames, in case the key frame that answered
// was lost too.
static void ask_for_key_frame(TiSkelDec* self, State& st, const char* why) {
  st.discont = true;
  if (st.asked_for_key && ++st.dropped_since_ask < kAskAgain)
    return;
  st.asked_for_key = true;
  st.dropped_since_ask = 0;
  GST_DEBUG_OBJECT(self, "asking upstream for a key frame: %s", why);
  gst_pad_push_event(GST_BASE_TRANSFORM_SINK_PAD(self),
                     gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 0));
}

// A frame the decoder refused (truncated, corrupt): dropped with a warning naming the problem (at
// most one a second, counting the others), and a key frame asked for; after max-errors such frames
// in a row, the error that stops the element.
static GstFlowReturn drop_corrupt_frame(TiSkelDec* self, State& st, const Settings& s,
                                        const char* problem) {
  ++st.errors_in_row;
  {
    const ti::gst::ObjectLock lock(self);
    ++self->impl->stats.corrupt;
  }
  if (s.max_errors >= 0 && st.errors_in_row > s.max_errors) {
    GST_ELEMENT_ERROR(self, STREAM, DECODE,
                      ("%d corrupt frames in a row; the last: %s", st.errors_in_row, problem),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  std::uint64_t frames = 0;
  if (st.warnings.event(0, std::uint64_t(g_get_monotonic_time()) * GST_USECOND, frames))
    GST_ELEMENT_WARNING(self, STREAM, DECODE,
                        ("Dropped %" G_GUINT64_FORMAT " corrupt frame(s) since the last warning; "
                         "the last: %s",
                         frames, problem),
                        (nullptr));
  ask_for_key_frame(self, st, "corrupt frame");
  return GST_BASE_TRANSFORM_FLOW_DROPPED;
}

// A config frame (the stream's skeleton alone, checked): counted, and no cloud.
static GstFlowReturn drop_config_frame(TiSkelDec* self, const State& st) {
  {
    const ti::gst::ObjectLock lock(self);
    ++self->impl->stats.config_frames;
  }
  GST_DEBUG_OBJECT(self, "config frame %u: a skeleton of %d links", st.frame.frame_number,
                   st.frame.skeleton->size());
  return GST_BASE_TRANSFORM_FLOW_DROPPED;
}

// A delta frame without its reference: counted as waiting, dropped, and a key frame asked for.
static GstFlowReturn drop_unreferenced_delta(TiSkelDec* self, State& st) {
  {
    const ti::gst::ObjectLock lock(self);
    ++self->impl->stats.waiting;
  }
  GST_DEBUG_OBJECT(self, "delta frame without its reference dropped");
  ask_for_key_frame(self, st, "delta frame without its reference");
  return GST_BASE_TRANSFORM_FLOW_DROPPED;
}

// A frame decoded, the stream resumes: the run of errors and the key-frame requests end, and the
// first cloud after dropped frames carries DISCONT.
static void resume_after_drops(State& st, GstBuffer* outbuf) {
  st.errors_in_row = 0;
  st.asked_for_key = false;
  st.dropped_since_ask = 0;
  if (st.discont) {
    GST_BUFFER_FLAG_SET(outbuf, GST_BUFFER_FLAG_DISCONT);
    st.discont = false;
  }
}

// The decoded frame into the output buffer: its frame number as the offset, the cloud's memory
// and the skeleton as a TiSkeletonMeta. false, with an error posted, when the cloud makes no
// buffer.
static bool fill_output(TiSkelDec* self, GstBuffer* outbuf, const ti::codec::SkelDecodedFrame& f) {
  GST_BUFFER_OFFSET(outbuf) = f.frame_number;
  GST_BUFFER_OFFSET_END(outbuf) = GST_BUFFER_OFFSET_NONE;
  try {
    GstBuffer* cloud = ti::gst::cloud_to_buffer(f.cloud);
    gst_buffer_append_memory(outbuf, gst_buffer_get_all_memory(cloud));
    gst_buffer_unref(cloud);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot make the cloud buffer: %s", e.what()),
                      (nullptr));
    return false;
  }
  ti::gst::SkeletonFit fit;
  fit.skeleton = f.skeleton;
  fit.pose = f.pose;
  fit.link_transforms = f.link_transforms;
  fit.joint_positions_m = ti::core::joint_positions(*f.skeleton, f.link_transforms);
  fit.state = "decoded";
  fit.matched_fraction = 1;
  ti::gst::add_skeleton_meta(outbuf, std::move(fit));
  GST_DEBUG_OBJECT(self, "decoded frame %u (%s), %zu points", f.frame_number,
                   f.key ? "key" : "delta", f.cloud.size());
  return true;
}

// One frame in the statistics, under the object lock (the stats property reads them so).
static void count_frame(TiSkelDec* self, const ti::codec::SkelDecodedFrame& f, gsize bytes,
                        double ms) {
  const ti::gst::ObjectLock lock(self);
  Stats& t = self->impl->stats;
  ++t.frames;
  t.key_frames += f.key;
  t.bytes += bytes;
  t.points += f.cloud.size();
  t.decode_ms += ms;
}

// The ti-skeldec element message with the decoded frame's figures (post-messages).
static void post_frame(TiSkelDec* self, GstClockTime running, const ti::codec::SkelDecodedFrame& f,
                       gsize bytes, double ms) {
  GstStructure* m = ti::gst::StructureBuilder("ti-skeldec")
                        .set("timestamp", guint64(running))
                        .set("frame-number", guint(f.frame_number))
                        .set("key", bool(gboolean(f.key)))
                        .set("residual-level", gint(f.residual_level))
                        .set("bytes", guint64(bytes))
                        .set("points", guint64(f.cloud.size()))
                        .set("decode-ms", double(ms))
                        .take();
  // The posed skeleton: each link's name and its joint's position (x, y, z in metres, world).
  if (f.skeleton && f.link_transforms.size() == f.skeleton->links.size()) {
    GValue names = G_VALUE_INIT, joints = G_VALUE_INIT, v = G_VALUE_INIT;
    g_value_init(&names, GST_TYPE_ARRAY);
    g_value_init(&joints, GST_TYPE_ARRAY);
    for (std::size_t l = 0; l < f.skeleton->links.size(); ++l) {
      const ti::core::Link& link = f.skeleton->links[l];
      g_value_init(&v, G_TYPE_STRING);
      g_value_set_string(&v, link.name.c_str());
      gst_value_array_append_and_take_value(&names, &v);
      const Eigen::Vector3d joint = f.link_transforms[l] * link.joint_rest_m;
      for (int k = 0; k < 3; ++k) {
        g_value_init(&v, G_TYPE_DOUBLE);
        g_value_set_double(&v, joint[k]);
        gst_value_array_append_and_take_value(&joints, &v);
      }
    }
    gst_structure_take_value(m, "links", &names);
    gst_structure_take_value(m, "joints", &joints);
  }
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), m));
}

static GstFlowReturn ti_skel_dec_transform(GstBaseTransform* trans, GstBuffer* inbuf,
                                           GstBuffer* outbuf) {
  auto* self = TI_SKEL_DEC(trans);
  State& st = *self->impl->state;
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);

  const ti::gst::ScopedBufferMap map(inbuf);
  if (!map.ok()) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Cannot read the frame buffer"), (nullptr));
    return GST_FLOW_ERROR;
  }
  const double t0 = ti::core::thread_cpu_ms();
  ti::codec::SkelDecodeStatus status;
  try {
    status = st.decoder.decode(map.bytes(), st.frame);
  } catch (const std::exception& e) {
    return drop_corrupt_frame(self, st, s, e.what());
  }
  if (status == ti::codec::SkelDecodeStatus::kConfig)
    return drop_config_frame(self, st);
  if (status == ti::codec::SkelDecodeStatus::kNeedKeyFrame)
    return drop_unreferenced_delta(self, st);
  resume_after_drops(st, outbuf);
  const double ms = ti::core::thread_cpu_ms() - t0;
  const ti::codec::SkelDecodedFrame& f = st.frame;
  if (!fill_output(self, outbuf, f))
    return GST_FLOW_ERROR;
  count_frame(self, f, map.bytes().size(), ms);
  if (s.post_messages)
    post_frame(self,
               gst_segment_to_running_time(&trans->segment, GST_FORMAT_TIME, GST_BUFFER_PTS(inbuf)),
               f, map.bytes().size(), ms);
  return GST_FLOW_OK;
}

static void ti_skel_dec_class_init(TiSkelDecClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass* trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiSkelDec, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiSkelDec, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiSkelDec, &ti_skel_dec_parent_class>;
  trans_class->start = ti_skel_dec_start;
  trans_class->stop = ti_skel_dec_stop;
  trans_class->sink_event = ti_skel_dec_sink_event;
  trans_class->transform_caps =
      ti::plugin::transform_media_type<ti::gst::kSkelMediaType, ti::gst::kCloudMediaType>;
  trans_class->prepare_output_buffer = ti_skel_dec_prepare_output_buffer;
  trans_class->transform = ti_skel_dec_transform;
  trans_class->passthrough_on_same_caps = FALSE;

  const auto playing = ti::plugin::kPlaying;
  properties.add(
      gobject_class,
      g_param_spec_int("max-errors", "Max errors",
                       "Corrupt frames in a row that are dropped (each posts a bus message "
                       "naming the problem) before the element stops with an error (-1: never)",
                       -1, G_MAXINT, kDefaultMaxErrors, playing),
      &Settings::max_errors);
  properties.add(
      gobject_class,
      g_param_spec_boolean("post-messages", "Post messages",
                           "Post a ti-skeldec element message with every decoded frame's "
                           "figures",
                           FALSE, playing),
      &Settings::post_messages);
  properties.add(
      gobject_class,
      g_param_spec_int("upsample", "Upsample",
                       "Points per grid cell side: each shown cell becomes upsample x upsample "
                       "points, their radius and colour interpolated from the neighbouring cells "
                       "(docs/bitstream.md, \"Reconstruction\"); 1: one point per cell, at its "
                       "centre. Read when streaming starts",
                       1, 4, kDefaultUpsample, ti::plugin::kReadyOnly),
      &Settings::upsample);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "Since the last READY->PAUSED: frames (decoded), key-frames, "
                         "config-frames (the stream's skeleton alone, which make no cloud), "
                         "waiting (delta frames dropped for want of their key frame), corrupt, "
                         "bytes, "
                         "points, mean-decode-ms (CPU time of the streaming thread)",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](const Impl& impl, GValue* value) {
        const Stats& t = impl.stats;
        g_value_take_boxed(value, ti::gst::StructureBuilder("application/x-ti-skeldec-stats")
                                      .set("frames", guint64(t.frames))
                                      .set("key-frames", guint64(t.key_frames))
                                      .set("config-frames", guint64(t.config_frames))
                                      .set("waiting", guint64(t.waiting))
                                      .set("corrupt", guint64(t.corrupt))
                                      .set("bytes", guint64(t.bytes))
                                      .set("points", guint64(t.points))
                                      .set("mean-decode-ms",
                                           double(t.frames ? t.decode_ms / double(t.frames) : 0.0))
                                      .take());
      });

  ti::plugin::add_sink_and_src(element_class, ti::gst::kSkelTemplateCaps,
                               ti::gst::kCloudTemplateCaps);
  ti::plugin::set_metadata(
      element_class, "Skeleton codec decoder", "Codec/Decoder/Video",
      "Rebuilds a performer's point cloud from the skeleton codec's motion and residual maps");
  GST_DEBUG_CATEGORY_INIT(ti_skel_dec_debug, "tiskeldec", 0, "skeleton codec decoder");
}

static void ti_skel_dec_init(TiSkelDec* self) {
  self->impl = new Impl();
}
