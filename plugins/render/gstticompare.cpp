/**
 * SECTION:element-ticompare
 * @title: ticompare
 *
 * Measures a test cloud stream against a reference cloud stream.
 *
 * The element has two sink pads, `reference` and `test` (application/x-ti-cloud), matched by
 * running time (docs/metrics.md). For every matched pair it posts an element message
 * "ti-compare" with the quality figures, and at the end of the stream (or when the element stops)
 * a "ti-compare-summary" message with their means. The test stream passes on through the source
 * pad, so the element can sit in front of a renderer or a fakesink.
 *
 * A frame is matched when both pads' running times lie within #ticompare:tolerance of each other
 * (0: half a frame at the test stream's frame rate, 10 ms without one); otherwise the earlier one
 * is left unmatched and counted (unmatched-reference, unmatched-test; an unmatched test frame
 * still passes on). A gap (GAP event) is an unmatched frame too, and is not passed on. When one
 * input ends, the other's remaining frames are unmatched.
 *
 * "ti-compare" fields: timestamp (guint64, running time), reference-points and test-points
 * (guint64); with #ticompare:rendered, psnr-db and foreground-psnr-db (the six-view rendered
 * PSNR, full image and foreground); with #ticompare:geometry, d1-psnr-db, luma-psnr-db,
 * rgb-psnr-db, peak-m (the D1 peak), mean-distance-mm and p95-distance-mm (test to reference)
 * and reference-mean-distance-mm (reference to test). Identical frames give +infinity.
 *
 * With #ticompare:fidelity, both clouds are also measured against the person: the true surface
 * that the reference frames' TiPoseMeta carries (tistudiosrc true-surface=true; docs/metrics.md,
 * "Fidelity to the person"): fidelity-psnr-db, fidelity-foreground-psnr-db, surface-mean-mm and
 * surface-p95-mm for the test cloud, and the same with the prefix reference- for the captured
 * cloud itself. Frames without a true surface are compared without them: a source may carry it
 * on some frames only, as it costs about 0.4 s of CPU a frame (a warning says so once when a
 * frame without one comes before any frame with one).
 *
 * "ti-compare-summary" fields: frames, unmatched-reference, unmatched-test, and for each PSNR
 * (fidelity's too) its mean over the frames where it is finite (`-mean`), its minimum (`-min`)
 * and the number of identical frames (`-identical`); mean-distance-mm-mean, p95-distance-mm-mean,
 * and with fidelity surface-mean-mm-mean, surface-p95-mm-mean and their reference- pair.
 *
 * ## Example launch lines
 *
 * Decoded clouds against the originals, both as PLY files, with the figures on the bus:
 * |[
 * gst-launch-1.0 -m ticompare name=c ! fakesink \
 *     multifilesrc location=ref-%05d.ply caps=application/x-ply ! tiplydec ! c.reference \
 *     multifilesrc location=dec-%05d.ply caps=application/x-ply ! tiplydec ! c.test
 * ]|
 *
 * The skeleton codec's fidelity to the person (one of the twelve clusters; docs/metrics.md):
 * |[
 * gst-launch-1.0 -m tifuse name=f ! tee name=t ! queue ! c.reference \
 *     t. ! queue ! tiskelenc ! tiskeldec ! c.test ticompare name=c fidelity=true ! fakesink \
 *     tistudiosrc cluster=0 output=rgbd true-surface=true num-buffers=4 ! queue ! f.sink_0
 * ]|
 *
 * See also: #tirender, #tiskeldec, #tistudiosrc
 */
#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "element_class.h"
#include "elements.h"
#include "gst/aggregator_time.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "gst/pad_template.h"
#include "gst/pose_meta.h"
#include "gst/structure_builder.h"
#include "metrics/fidelity.h"
#include "metrics/frame_quality.h"
#include "param_flags.h"
#include "property_table.h"

GST_DEBUG_CATEGORY_STATIC(ti_compare_debug);
#define GST_CAT_DEFAULT ti_compare_debug

#define TI_TYPE_COMPARE (ti_compare_get_type())
G_DECLARE_FINAL_TYPE(TiCompare, ti_compare, TI, COMPARE, GstAggregator)

namespace {

struct Settings {
  bool rendered = true, geometry = true;
  int width = 640, height = 480;
  double peak_m = 0;
  guint64 tolerance = 0;
  bool fidelity = false;
};

struct Impl {
  Settings settings;                                    // guarded by the object lock
  ti::metrics::QualitySummary summary;                  // guarded by the object lock
  guint64 unmatched_reference = 0, unmatched_test = 0;  // guarded by the object lock
  bool summary_posted = false;
  bool warned_no_surface = false;         // streaming thread only
  bool seen_surface = false;              // streaming thread only
  GstAggregatorPad* reference = nullptr;  // owned by the element
  GstAggregatorPad* test = nullptr;
};

ti::plugin::PropertyTable<Impl> properties;

}  // namespace

struct _TiCompare {
  GstAggregator parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiCompare, ti_compare, GST_TYPE_AGGREGATOR)
GST_ELEMENT_REGISTER_DEFINE(ticompare, "ticompare", GST_RANK_NONE, TI_TYPE_COMPARE)

// The running time of the buffer at the head of `pad` (left there), or nullopt when it has none
// (a gap, no PTS, or outside the segment: such a frame cannot be matched).
static std::optional<GstClockTime> head_time(GstAggregatorPad* pad, GstBuffer* buffer) {
  // A GAP (the base class turns GAP events into empty buffers flagged so) has no cloud.
  if (GST_BUFFER_FLAG_IS_SET(buffer, GST_BUFFER_FLAG_GAP) || gst_buffer_get_size(buffer) == 0)
    return std::nullopt;
  return ti::gst::running_time_of(ti::gst::pad_segment(pad), buffer);
}

static GstClockTime tolerance_of(TiCompare* self, guint64 tolerance) {
  if (tolerance > 0)
    return tolerance;
  GstCaps* caps = gst_pad_get_current_caps(GST_PAD(self->impl->test));
  GstClockTime t = 10 * GST_MSECOND;
  if (caps) {
    gint n = 0, d = 0;
    if (gst_structure_get_fraction(gst_caps_get_structure(caps, 0), "framerate", &n, &d) && n > 0)
      t = gst_util_uint64_scale(GST_SECOND, guint64(d), 2 * guint64(n));
    gst_caps_unref(caps);
  }
  return t;
}

static void set_psnr(GstStructure* s, const char* name, double db) {
  ti::gst::Fields(s).set(name, double(db));
}

static void post_summary(TiCompare* self) {
  GST_OBJECT_LOCK(self);
  if (self->impl->summary_posted) {
    GST_OBJECT_UNLOCK(self);
    return;
  }
  self->impl->summary_posted = true;
  const ti::metrics::QualitySummary sum = self->impl->summary;
  const guint64 ur = self->impl->unmatched_reference, ut = self->impl->unmatched_test;
  GST_OBJECT_UNLOCK(self);
  GstStructure* s = ti::gst::StructureBuilder("ti-compare-summary")
                        .set("frames", guint64(sum.frames))
                        .set("unmatched-reference", guint64(ur))
                        .set("unmatched-test", guint64(ut))
                        .take();
  const std::pair<const char*, const ti::metrics::QualitySummary::Figure*> figures[] = {
      {"psnr-db", &sum.psnr_db},
      {"foreground-psnr-db", &sum.foreground_psnr_db},
      {"d1-psnr-db", &sum.d1_psnr_db},
      {"luma-psnr-db", &sum.luma_psnr_db},
      {"rgb-psnr-db", &sum.rgb_psnr_db},
      {"fidelity-psnr-db", &sum.fidelity_psnr_db},
      {"fidelity-foreground-psnr-db", &sum.fidelity_foreground_psnr_db},
      {"reference-fidelity-psnr-db", &sum.reference_fidelity_psnr_db},
      {"reference-fidelity-foreground-psnr-db", &sum.reference_fidelity_foreground_psnr_db},
  };
  for (const auto& [name, f] : figures) {
    if (f->frames == 0)
      continue;
    const std::string n = name;
    const bool all_identical = f->infinite == f->frames;
    set_psnr(s, (n + "-mean").c_str(),
             all_identical ? std::numeric_limits<double>::infinity() : f->mean);
    set_psnr(s, (n + "-min").c_str(), f->min);
    ti::gst::Fields(s).set(n + "-identical", guint64(f->infinite));
  }
  if (sum.mean_distance_mm.frames > 0)
    ti::gst::Fields(s)
        .set("mean-distance-mm-mean", double(sum.mean_distance_mm.mean))
        .set("p95-distance-mm-mean", double(sum.p95_distance_mm.mean));
  if (sum.surface_mean_mm.frames > 0)
    ti::gst::Fields(s)
        .set("surface-mean-mm-mean", double(sum.surface_mean_mm.mean))
        .set("surface-p95-mm-mean", double(sum.surface_p95_mm.mean))
        .set("reference-surface-mean-mm-mean", double(sum.reference_surface_mean_mm.mean))
        .set("reference-surface-p95-mm-mean", double(sum.reference_surface_p95_mm.mean));
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

// Compares one pair and posts its message. Throws core::Error for a bad cloud buffer.
static void compare_pair(TiCompare* self, GstBuffer* ref, GstBuffer* test, GstClockTime rt) {
  const Settings st = ti::gst::locked_copy(self, self->impl->settings);
  ti::metrics::CompareOptions o;
  o.rendered = st.rendered;
  o.geometry = st.geometry;
  o.render.width = st.width;
  o.render.height = st.height;
  o.peak_m = st.peak_m;
  const ti::core::PointCloud ref_cloud = ti::gst::cloud_from_buffer(ref);
  const ti::core::PointCloud test_cloud = ti::gst::cloud_from_buffer(test);
  ti::metrics::FrameQuality q = ti::metrics::compare_frame(ref_cloud, test_cloud, o);
  if (st.fidelity) {
    const ti::gst::PoseSample* pose = ti::gst::get_pose_meta(ref);
    if (pose && pose->surface && pose->surface->triangles) {
      self->impl->seen_surface = true;
      const ti::gst::TrueSurfaceSample& ts = *pose->surface;
      const ti::metrics::TrueSurface truth =
          ti::metrics::TrueSurface::from_mesh(ts.positions, *ts.triangles, ts.rgb);
      ti::metrics::FidelityOptions fo;
      fo.render = o.render;
      q.fidelity = ti::metrics::measure_fidelity_as_captured(truth, ref_cloud, test_cloud, fo);
      q.reference_fidelity =
          ti::metrics::measure_fidelity_as_captured(truth, ref_cloud, ref_cloud, fo);
    } else if (!self->impl->warned_no_surface && !self->impl->seen_surface) {
      self->impl->warned_no_surface = true;
      GST_ELEMENT_WARNING(self, STREAM, FAILED,
                          ("fidelity=true, but the reference frames carry no true surface"),
                          ("the studio attaches it with tistudiosrc true-surface=true; frames "
                           "without it are compared without fidelity"));
    }
  }
  GstStructure* s = ti::gst::StructureBuilder("ti-compare")
                        .set("timestamp", guint64(rt))
                        .set("reference-points", guint64(q.reference_points))
                        .set("test-points", guint64(q.test_points))
                        .take();
  if (q.rendered) {
    set_psnr(s, "psnr-db", q.rendered->psnr_db);
    set_psnr(s, "foreground-psnr-db", q.rendered->foreground_psnr_db);
  }
  if (q.geometry) {
    const ti::metrics::CloudQuality& g = *q.geometry;
    set_psnr(s, "d1-psnr-db", g.d1_psnr_db);
    set_psnr(s, "luma-psnr-db", g.luma_psnr_db);
    set_psnr(s, "rgb-psnr-db", g.rgb_psnr_db);
    ti::gst::Fields(s)
        .set("peak-m", double(g.peak_m))
        .set("mean-distance-mm", double(1e3 * g.test_to_reference.mean_distance_m))
        .set("p95-distance-mm", double(1e3 * g.test_to_reference.p95_distance_m))
        .set("reference-mean-distance-mm", double(1e3 * g.reference_to_test.mean_distance_m));
  }
  const std::pair<const char*, const std::optional<ti::metrics::Fidelity>*> fidelities[] = {
      {"", &q.fidelity}, {"reference-", &q.reference_fidelity}};
  for (const auto& [prefix, f] : fidelities) {
    if (!*f)
      continue;
    const std::string p = prefix;
    set_psnr(s, (p + "fidelity-psnr-db").c_str(), (*f)->rendered.psnr_db);
    set_psnr(s, (p + "fidelity-foreground-psnr-db").c_str(), (*f)->rendered.foreground_psnr_db);
    ti::gst::Fields(s)
        .set(p + "surface-mean-mm", double(1e3 * (*f)->distance.mean_m))
        .set(p + "surface-p95-mm", double(1e3 * (*f)->distance.p95_m));
  }
  {
    const ti::gst::ObjectLock lock(self);
    self->impl->summary.add(q);
  }
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

static GstFlowReturn ti_compare_update_src_caps(GstAggregator* agg, GstCaps* downstream,
                                                GstCaps** ret) {
  TiCompare* self = TI_COMPARE(agg);
  *ret = nullptr;
  GstCaps* caps = gst_pad_get_current_caps(GST_PAD(self->impl->test));
  if (!caps)
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  return ti::gst::offer_src_caps(agg, caps, downstream, ret, "the test stream's caps");
}

// Passes the test stream's head buffer on (taking it).
static GstFlowReturn forward_test(TiCompare* self, GstBuffer* test) {
  GstAggregator* agg = GST_AGGREGATOR(self);
  GstAggregatorPad* pad = self->impl->test;
  GstBuffer* out = gst_aggregator_pad_pop_buffer(pad);
  gst_buffer_unref(test);
  if (!out)
    return GST_FLOW_OK;
  // Keep the test stream's timestamps: convert its running time to the output segment's time.
  const GstSegment segment = ti::gst::pad_segment(pad);
  if (GST_BUFFER_PTS_IS_VALID(out) && segment.format == GST_FORMAT_TIME) {
    const GstClockTime rt =
        gst_segment_to_running_time(&segment, GST_FORMAT_TIME, GST_BUFFER_PTS(out));
    out = gst_buffer_make_writable(out);
    GST_BUFFER_PTS(out) =
        GST_CLOCK_TIME_IS_VALID(rt) ? ti::gst::output_position_of(agg, rt) : GST_CLOCK_TIME_NONE;
    GST_BUFFER_DTS(out) = GST_CLOCK_TIME_NONE;
    ti::gst::advance_output_position(agg, GST_BUFFER_PTS(out));
  }
  return gst_aggregator_finish_buffer(agg, out);
}

// The reference head frame left unmatched (taking `ref`): dropped and counted.
static void drop_reference(TiCompare* self, GstBuffer* ref) {
  gst_buffer_unref(ref);
  gst_aggregator_pad_drop_buffer(self->impl->reference);
  {
    const ti::gst::ObjectLock lock(self);
    ++self->impl->unmatched_reference;
  }
}

// The test head frame left unmatched (taking `test`): counted, and passed on unless it is a gap.
static GstFlowReturn pass_unmatched_test(TiCompare* self, GstBuffer* test) {
  {
    const ti::gst::ObjectLock lock(self);
    ++self->impl->unmatched_test;
  }
  // A gap has no cloud for downstream: dropped.
  if (GST_BUFFER_FLAG_IS_SET(test, GST_BUFFER_FLAG_GAP) || gst_buffer_get_size(test) == 0) {
    gst_buffer_unref(test);
    gst_aggregator_pad_drop_buffer(self->impl->test);
    return GST_FLOW_OK;
  }
  return forward_test(self, test);
}

// Both head frames, at running times `a` (reference) and `b` (test), taking both: compared when
// they lie within the tolerance of each other, else the earlier one is left unmatched.
static GstFlowReturn match_pair(TiCompare* self, GstBuffer* ref, GstBuffer* test, GstClockTime a,
                                GstClockTime b, GstClockTime tolerance) {
  if (b > a && b - a > tolerance) {
    drop_reference(self, ref);
    gst_buffer_unref(test);
    return GST_FLOW_OK;
  }
  if (a > b && a - b > tolerance) {
    gst_buffer_unref(ref);
    return pass_unmatched_test(self, test);
  }
  try {
    compare_pair(self, ref, test, b);
  } catch (const std::exception& e) {
    gst_buffer_unref(ref);
    gst_buffer_unref(test);
    GST_ELEMENT_ERROR(self, STREAM, DECODE, ("Cannot compare the clouds: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  gst_buffer_unref(ref);
  gst_aggregator_pad_drop_buffer(self->impl->reference);
  return forward_test(self, test);
}

static GstFlowReturn ti_compare_aggregate(GstAggregator* agg, gboolean timeout) {
  TiCompare* self = TI_COMPARE(agg);
  Impl& impl = *self->impl;
  GstBuffer* ref = gst_aggregator_pad_peek_buffer(impl.reference);
  GstBuffer* test = gst_aggregator_pad_peek_buffer(impl.test);
  const bool ref_eos = !ref && gst_aggregator_pad_is_eos(impl.reference);
  const bool test_eos = !test && gst_aggregator_pad_is_eos(impl.test);
  if (!ref && !test) {
    if (ref_eos && test_eos) {
      post_summary(self);
      return GST_FLOW_EOS;
    }
    return GST_AGGREGATOR_FLOW_NEED_DATA;
  }
  // One side is waiting for data (not ended): wait, unless a live timeout says go on.
  if ((!ref && !ref_eos) || (!test && !test_eos)) {
    if (!timeout) {
      if (ref)
        gst_buffer_unref(ref);
      if (test)
        gst_buffer_unref(test);
      return GST_AGGREGATOR_FLOW_NEED_DATA;
    }
  }
  const guint64 tol_setting = ti::gst::locked_copy(self, impl.settings.tolerance);
  const GstClockTime tolerance = tolerance_of(self, tol_setting);
  const std::optional<GstClockTime> rt_ref = ref ? head_time(impl.reference, ref) : std::nullopt;
  const std::optional<GstClockTime> rt_test = test ? head_time(impl.test, test) : std::nullopt;
  if (ref && (!test || !rt_ref)) {
    drop_reference(self, ref);
    if (test)
      gst_buffer_unref(test);
    return GST_FLOW_OK;
  }
  if (test && (!ref || !rt_test)) {
    if (ref)
      gst_buffer_unref(ref);
    return pass_unmatched_test(self, test);
  }
  // Both present with running times.
  return match_pair(self, ref, test, *rt_ref, *rt_test, tolerance);
}

// A new run of figures: at the start, and after a flushing seek.
static void reset_figures(TiCompare* self) {
  const ti::gst::ObjectLock lock(self);
  self->impl->summary = {};
  self->impl->unmatched_reference = self->impl->unmatched_test = 0;
  self->impl->summary_posted = false;
}

static gboolean ti_compare_start(GstAggregator* agg) {
  reset_figures(TI_COMPARE(agg));
  return TRUE;
}

static GstFlowReturn ti_compare_flush(GstAggregator* agg) {
  reset_figures(TI_COMPARE(agg));
  return GST_AGGREGATOR_CLASS(ti_compare_parent_class)->flush
             ? GST_AGGREGATOR_CLASS(ti_compare_parent_class)->flush(agg)
             : GST_FLOW_OK;
}

// A new caps on the test pad are the output's new caps.
static gboolean ti_compare_sink_event(GstAggregator* agg, GstAggregatorPad* pad, GstEvent* event) {
  if (GST_EVENT_TYPE(event) == GST_EVENT_CAPS && pad == TI_COMPARE(agg)->impl->test)
    gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg));
  return GST_AGGREGATOR_CLASS(ti_compare_parent_class)->sink_event(agg, pad, event);
}

static gboolean ti_compare_stop(GstAggregator* agg) {
  TiCompare* self = TI_COMPARE(agg);
  // Stopped before the end (an error, or the application quit): the summary of what was seen.
  GST_OBJECT_LOCK(self);
  const bool any = self->impl->summary.frames > 0 || self->impl->unmatched_reference > 0 ||
                   self->impl->unmatched_test > 0;
  GST_OBJECT_UNLOCK(self);
  if (any)
    post_summary(self);
  return TRUE;
}

// The stats property (under the object lock).
static void get_stats(const Impl& impl, GValue* value) {
  const ti::metrics::QualitySummary& q = impl.summary;
  auto mean = [](const ti::metrics::QualitySummary::Figure& f) {
    return f.frames > 0 && f.infinite == f.frames ? std::numeric_limits<double>::infinity()
                                                  : f.mean;
  };
  GstStructure* st = ti::gst::StructureBuilder("stats")
                         .set("frames", guint64(q.frames))
                         .set("unmatched-reference", guint64(impl.unmatched_reference))
                         .set("unmatched-test", guint64(impl.unmatched_test))
                         .set("psnr-db-mean", double(mean(q.psnr_db)))
                         .set("d1-psnr-db-mean", double(mean(q.d1_psnr_db)))
                         .take();
  if (q.fidelity_psnr_db.frames > 0)
    ti::gst::Fields(st)
        .set("fidelity-psnr-db-mean", double(mean(q.fidelity_psnr_db)))
        .set("surface-mean-mm-mean", double(q.surface_mean_mm.mean))
        .set("reference-fidelity-psnr-db-mean", double(mean(q.reference_fidelity_psnr_db)));
  g_value_take_boxed(value, st);
}

static void ti_compare_class_init(TiCompareClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  GstAggregatorClass* agg_class = GST_AGGREGATOR_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiCompare, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiCompare, properties>;
  gobject_class->finalize = ti::plugin::finalize_impl<TiCompare, &ti_compare_parent_class>;
  agg_class->aggregate = ti_compare_aggregate;
  agg_class->update_src_caps = ti_compare_update_src_caps;
  agg_class->start = ti_compare_start;
  agg_class->stop = ti_compare_stop;
  agg_class->flush = ti_compare_flush;
  agg_class->sink_event = ti_compare_sink_event;
  // Live: a frame waits for its partner until its time plus the latency, then goes on.
  agg_class->get_next_time = gst_aggregator_simple_get_next_time;

  const auto playing = ti::plugin::kPlaying;
  properties.add(
      gobject_class,
      g_param_spec_boolean("rendered", "Rendered PSNR",
                           "Measure the rendered PSNR over six views (the original method's "
                           "measure)",
                           TRUE, playing),
      &Settings::rendered);
  properties.add(
      gobject_class,
      g_param_spec_boolean("geometry", "Geometry",
                           "Measure D1 and colour PSNR and the neighbour distances", TRUE, playing),
      &Settings::geometry);
  properties.add(gobject_class,
                 g_param_spec_int("render-width", "Render width", "Width of the six views, pixels",
                                  16, 16384, 640, playing),
                 &Settings::width);
  properties.add(gobject_class,
                 g_param_spec_int("render-height", "Render height",
                                  "Height of the six views, pixels", 16, 16384, 480, playing),
                 &Settings::height);
  properties.add(
      gobject_class,
      g_param_spec_double("peak", "Peak",
                          "D1 PSNR peak, metres (0: the reference's largest bounding-box edge)", 0,
                          1e6, 0, playing),
      &Settings::peak_m);
  properties.add(
      gobject_class,
      g_param_spec_uint64("tolerance", "Tolerance",
                          "Largest difference of running time of a matched pair, ns (0: half a "
                          "frame of the test stream, 10 ms without a frame rate)",
                          0, G_MAXUINT64, 0, playing),
      &Settings::tolerance);
  properties.add(
      gobject_class,
      g_param_spec_boolean(
          "fidelity", "Fidelity",
          "Also measure both clouds against the person: the true surface that the reference "
          "frames' pose meta carries (tistudiosrc true-surface=true); docs/metrics.md",
          FALSE, playing),
      &Settings::fidelity);
  properties.add_read_only(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "frames, unmatched-reference, unmatched-test, psnr-db-mean, "
                         "d1-psnr-db-mean, and with fidelity fidelity-psnr-db-mean, "
                         "surface-mean-mm-mean and reference-fidelity-psnr-db-mean",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      get_stats);

  // Any cloud on either input; the output is the test stream.
  for (const char* name : {"reference", "test"})
    ti::gst::add_pad_template(element_class, name, GST_PAD_SINK, GST_PAD_ALWAYS,
                              ti::gst::kCloudMediaType, GST_TYPE_AGGREGATOR_PAD);
  ti::gst::add_pad_template(element_class, "src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            ti::gst::kCloudMediaType, GST_TYPE_AGGREGATOR_PAD);
  ti::plugin::set_metadata(element_class, "Point cloud comparison", "Filter/Analyzer",
                           "Measures a cloud stream against a reference: rendered "
                           "PSNR, D1 and colour PSNR, neighbour distances");
  GST_DEBUG_CATEGORY_INIT(ti_compare_debug, "ticompare", 0, "point cloud comparison");
}

static void ti_compare_init(TiCompare* self) {
  self->impl = new Impl();
  GstElementClass* klass = GST_ELEMENT_GET_CLASS(self);
  for (const char* name : {"reference", "test"}) {
    GstPadTemplate* templ = gst_element_class_get_pad_template(klass, name);
    auto* pad = GST_AGGREGATOR_PAD(g_object_new(GST_TYPE_AGGREGATOR_PAD, "name", name, "direction",
                                                GST_PAD_SINK, "template", templ, nullptr));
    gst_element_add_pad(GST_ELEMENT(self), GST_PAD(pad));
    (std::string(name) == "reference" ? self->impl->reference : self->impl->test) = pad;
  }
}
