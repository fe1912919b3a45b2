// ticlusterdemux through GstHarness, and the round trips demux <-> mux in pipelines (with
// tistudiosrc as the source of real cluster streams).
#include <gst/app/gstappsink.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cluster_frames.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "core/rig.h"
#include "gst/caps.h"
#include "gst/media_types.h"

using ti::test::Harness;
using ti::test::image;
using ti::test::kRoleSuffix;
using ti::test::memory_bytes;
using ti::test::Pipeline;
using ti::test::raw_caps;
using ti::test::temp_path;
using ti::test::tight_pixels;

namespace {

GstClockTime frame_time(int n) {
  return gst_util_uint64_scale(n, GST_SECOND, 15);
}

GstCaps* cluster_caps(const ti::core::Rig& rig, int cluster, int width, int height) {
  return ti::gst::make_cluster_caps(ti::gst::kClusterMediaType,
                                    {width, height, {15, 1}, *rig.find(cluster)});
}

// A video/x-ti-cluster buffer of frame `n`: four tight memories.
GstBuffer* cluster_buffer(int width, int height, int n) {
  GstBuffer* b = gst_buffer_new();
  for (int r = 0; r < 4; ++r) {
    const std::vector<std::uint8_t> px = image(r, width, height, n);
    gpointer data = g_memdup2(px.data(), px.size());
    gst_buffer_append_memory(b, gst_memory_new_wrapped(GST_MEMORY_FLAG_READONLY, data, px.size(), 0,
                                                       px.size(), data, g_free));
  }
  GST_BUFFER_PTS(b) = frame_time(n);
  GST_BUFFER_DURATION(b) = frame_time(n + 1) - frame_time(n);
  return b;
}

// A ticlusterdemux with a harness on the input and on each output that `linked` names.
class DemuxHarness {
 public:
  DemuxHarness(bool downstream_reads_video_meta,
               std::array<bool, 4> linked = {true, true, true, true})
      : element_(gst_element_factory_make("ticlusterdemux", nullptr)), bus_(element_.get()) {
    EXPECT_TRUE(element_);
    in_ = std::make_unique<Harness>(element_.get(), "sink", nullptr);
    for (int r = 0; r < 4; ++r) {
      if (!linked[r])
        continue;
      out_[r] = std::make_unique<Harness>(element_.get(), nullptr,
                                          (std::string("src_") + kRoleSuffix[r]).c_str());
      if (downstream_reads_video_meta)
        gst_harness_add_propose_allocation_meta(out(r), GST_VIDEO_META_API_TYPE, nullptr);
    }
    in_->play();
  }
  GstHarness* in() { return in_->get(); }
  GstHarness* out(int role) { return out_[role] ? out_[role]->get() : nullptr; }
  std::string error() { return bus_.error(); }
  guint64 stat(const char* field) { return ti::test::stat_uint(element_.get(), field); }

 private:
  ti::test::ObjectPtr<GstElement> element_;
  ti::test::ElementBus bus_;
  std::unique_ptr<Harness> in_;
  std::array<std::unique_ptr<Harness>, 4> out_;
};

class ClusterDemux : public ::testing::Test {
 protected:
  void SetUp() override {
    rig321_ = ti::test::write_rig(rig321_path_, 321, 240);
    rig320_ = ti::test::write_rig(rig320_path_, 320, 240);
  }
  void TearDown() override {
    std::filesystem::remove(rig321_path_);
    std::filesystem::remove(rig320_path_);
  }
  std::filesystem::path rig321_path_ = temp_path("demux-rig-321.yaml");
  std::filesystem::path rig320_path_ = temp_path("demux-rig-320.yaml");
  ti::core::Rig rig321_, rig320_;
};

bool same_data(GstBuffer* a, GstMemory* b) {
  GstMapInfo ma, mb;
  if (!gst_buffer_map(a, &ma, GST_MAP_READ))
    return false;
  if (!gst_memory_map(b, &mb, GST_MAP_READ)) {
    gst_buffer_unmap(a, &ma);
    return false;
  }
  const bool same = ma.data == mb.data;
  gst_memory_unmap(b, &mb);
  gst_buffer_unmap(a, &ma);
  return same;
}

}  // namespace

TEST_F(ClusterDemux, SharesTheMemoryWithAVideoMetaWhenDownstreamReadsIt) {
  DemuxHarness d(true);
  g_autoptr(GstCaps) caps = cluster_caps(rig321_, 4, 321, 240);
  gst_harness_set_src_caps(d.in(), gst_caps_ref(caps));
  GstBuffer* in = cluster_buffer(321, 240, 7);
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
  gst_buffer_ref(in);
  ASSERT_EQ(gst_harness_push(d.in(), in), GST_FLOW_OK);
  for (int r = 0; r < 4; ++r) {
    GstBuffer* out = gst_harness_pull(d.out(r));
    ASSERT_TRUE(out);
    g_autoptr(GstCaps) raw = gst_pad_get_current_caps(d.out(r)->sinkpad);
    g_autoptr(GstCaps) want = gst_caps_from_string(raw_caps(r, 321, 240).c_str());
    EXPECT_TRUE(gst_caps_is_subset(raw, want)) << gst_caps_to_string(raw);
    EXPECT_TRUE(same_data(out, gst_buffer_peek_memory(in, r))) << "camera " << r;
    const GstVideoMeta* meta = gst_buffer_get_video_meta(out);
    ASSERT_TRUE(meta) << "camera " << r;
    EXPECT_EQ(meta->stride[0], r == 3 ? 963 : 321);
    EXPECT_EQ(tight_pixels(out, raw), image(r, 321, 240, 7)) << "camera " << r;
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(7));
    EXPECT_EQ(GST_BUFFER_DURATION(out), frame_time(8) - frame_time(7));
    EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT));
    gst_buffer_unref(out);
  }
  gst_buffer_unref(in);
  EXPECT_EQ(d.stat("copies"), 0u);
}

TEST_F(ClusterDemux, RepacksToTheDefaultStrideForReadersWithoutVideoMeta) {
  DemuxHarness d(false);
  gst_harness_set_src_caps(d.in(), cluster_caps(rig321_, 4, 321, 240));
  ASSERT_EQ(gst_harness_push(d.in(), cluster_buffer(321, 240, 2)), GST_FLOW_OK);
  for (int r = 0; r < 4; ++r) {
    GstBuffer* out = gst_harness_pull(d.out(r));
    ASSERT_TRUE(out);
    EXPECT_EQ(gst_buffer_get_video_meta(out), nullptr);
    EXPECT_EQ(gst_buffer_get_size(out), (r == 3 ? 964u : 324u) * 240);
    g_autoptr(GstCaps) raw = gst_pad_get_current_caps(d.out(r)->sinkpad);
    EXPECT_EQ(tight_pixels(out, raw), image(r, 321, 240, 2)) << "camera " << r;
    gst_buffer_unref(out);
  }
  EXPECT_EQ(d.stat("copies"), 4u);
}

TEST_F(ClusterDemux, AlignedRowsAreSharedAsTheyAre) {
  DemuxHarness d(false);
  gst_harness_set_src_caps(d.in(), cluster_caps(rig320_, 0, 320, 240));
  GstBuffer* in = cluster_buffer(320, 240, 1);
  gst_buffer_ref(in);
  ASSERT_EQ(gst_harness_push(d.in(), in), GST_FLOW_OK);
  for (int r = 0; r < 4; ++r) {
    GstBuffer* out = gst_harness_pull(d.out(r));
    ASSERT_TRUE(out);
    EXPECT_EQ(gst_buffer_get_video_meta(out), nullptr);
    EXPECT_TRUE(same_data(out, gst_buffer_peek_memory(in, r))) << "camera " << r;
    EXPECT_EQ(memory_bytes(out, 0), image(r, 320, 240, 1));
    gst_buffer_unref(out);
  }
  gst_buffer_unref(in);
  EXPECT_EQ(d.stat("copies"), 0u);
}

TEST_F(ClusterDemux, MalformedBuffersAreErrorsNamingTheProblem) {
  {
    DemuxHarness d(true);
    gst_harness_set_src_caps(d.in(), cluster_caps(rig321_, 4, 321, 240));
    GstBuffer* b = cluster_buffer(321, 240, 0);
    gst_buffer_remove_memory(b, 3);
    EXPECT_EQ(gst_harness_push(d.in(), b), GST_FLOW_ERROR);
    EXPECT_EQ(d.error(),
              "Malformed cluster buffer: 3 memory blocks, expected 4 (reference, second, third, "
              "colour)");
  }
  {
    DemuxHarness d(true);
    gst_harness_set_src_caps(d.in(), cluster_caps(rig321_, 4, 321, 240));
    GstBuffer* b = cluster_buffer(321, 240, 0);
    gst_buffer_replace_memory(b, 1, gst_allocator_alloc(nullptr, 320 * 240, nullptr));
    EXPECT_EQ(gst_harness_push(d.in(), b), GST_FLOW_ERROR);
    EXPECT_EQ(d.error(),
              "Malformed cluster buffer: memory 1 (second) has 76800 bytes, expected 77040 for "
              "321x240 GRAY8");
  }
  {
    DemuxHarness d(true);
    gst_harness_set_src_caps_str(
        d.in(), "video/x-ti-cluster,width=321,height=240,framerate=15/1,cluster=1");
    EXPECT_EQ(d.error(), "Unusable cluster caps: caps field 'calib-reference': missing");
  }
}

TEST_F(ClusterDemux, AnUnlinkedOutputDoesNotStopTheOthers) {
  {
    DemuxHarness d(false, {true, false, false, true});
    gst_harness_set_src_caps(d.in(), cluster_caps(rig321_, 4, 321, 240));
    for (int n = 0; n < 3; ++n)
      ASSERT_EQ(gst_harness_push(d.in(), cluster_buffer(321, 240, n)), GST_FLOW_OK);
    EXPECT_EQ(gst_harness_buffers_received(d.out(0)), 3u);
    EXPECT_EQ(gst_harness_buffers_received(d.out(3)), 3u);
  }
  {
    DemuxHarness d(false, {false, false, false, false});
    gst_harness_set_src_caps(d.in(), cluster_caps(rig321_, 4, 321, 240));
    EXPECT_EQ(gst_harness_push(d.in(), cluster_buffer(321, 240, 0)), GST_FLOW_NOT_LINKED);
  }
}

TEST_F(ClusterDemux, MuxThenDemuxGivesBackThePixelsOfEveryCamera) {
  std::string desc =
      "ticlustermux name=m rig=" + rig321_path_.string() + " cluster=2 ! ticlusterdemux name=d";
  for (int r = 0; r < 4; ++r) {
    const std::string s = kRoleSuffix[r];
    desc += " appsrc name=in_" + s + " format=time caps=\"" + raw_caps(r, 321, 240) +
            "\" ! m.sink_" + s + " d.src_" + s + " ! queue ! appsink name=out_" + s + " sync=false";
  }
  Pipeline p(desc);
  ASSERT_TRUE(p);
  ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
  for (int r = 0; r < 4; ++r) {
    const std::string src = std::string("in_") + kRoleSuffix[r];
    for (int n = 0; n < 3; ++n) {
      GstBuffer* b = ti::test::raw_buffer(r, 321, 240, image(r, 321, 240, n), frame_time(n),
                                          frame_time(n + 1) - frame_time(n));
      ASSERT_EQ(p.push(src, b), GST_FLOW_OK);
    }
    p.end_of_stream(src);
  }
  for (int r = 0; r < 4; ++r) {
    GstElement* sink = p.element(std::string("out_") + kRoleSuffix[r]);
    for (int n = 0; n < 3; ++n) {
      GstSample* s = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 10 * GST_SECOND);
      ASSERT_TRUE(s) << "camera " << r << " frame " << n;
      g_autoptr(GstCaps) want = gst_caps_from_string(raw_caps(r, 321, 240).c_str());
      EXPECT_TRUE(gst_caps_is_subset(gst_sample_get_caps(s), want));
      EXPECT_EQ(tight_pixels(gst_sample_get_buffer(s), gst_sample_get_caps(s)),
                image(r, 321, 240, n))
          << "camera " << r << " frame " << n;
      EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(s)), frame_time(n));
      gst_sample_unref(s);
    }
    EXPECT_TRUE(gst_app_sink_is_eos(GST_APP_SINK(sink)) ||
                !gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 10 * GST_SECOND));
  }
}

namespace {

// tistudiosrc's cluster stream, and the same after demux -> four queues -> mux.
struct StudioRoundTrip {
  std::vector<GstSample*> direct, round;
  guint64 dropped = G_MAXUINT64, out = 0;
  ~StudioRoundTrip() {
    for (GstSample* s : direct)
      gst_sample_unref(s);
    for (GstSample* s : round)
      gst_sample_unref(s);
  }
};

std::string round_trip_pipeline(const std::filesystem::path& rig, int cluster, int frames) {
  const std::string c = std::to_string(cluster);
  std::string desc = "tistudiosrc rig=" + rig.string() + " cluster=" + c +
                     " num-buffers=" + std::to_string(frames) +
                     " ! tee name=t t. ! queue ! appsink name=direct sync=false"
                     " t. ! queue ! ticlusterdemux name=d ticlustermux name=m rig=" +
                     rig.string() + " cluster=" + c + " ! appsink name=round sync=false";
  for (const char* s : kRoleSuffix)
    desc += std::string(" d.src_") + s + " ! queue ! m.sink_" + s;
  return desc;
}

}  // namespace

TEST_F(ClusterDemux, TheStudiosStreamThroughDemuxAndMuxComesBackUnchanged) {
  const int frames = 4;
  StudioRoundTrip rt;
  {
    Pipeline p(round_trip_pipeline(rig321_path_, 5, frames));
    ASSERT_TRUE(p);
    ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
    for (int n = 0; n < frames; ++n) {
      GstSample* a = p.pull_sample("direct", 60 * GST_SECOND);
      GstSample* b = p.pull_sample("round", 60 * GST_SECOND);
      ASSERT_TRUE(a && b) << "frame " << n;
      rt.direct.push_back(a);
      rt.round.push_back(b);
    }
    const Pipeline::Run run = p.run_until_eos(60 * GST_SECOND);
    ASSERT_TRUE(run.eos || !run.error.empty());
    EXPECT_TRUE(run.eos) << run.error;
    GstElement* mux = p.element("m");
    rt.dropped = ti::test::stat_uint(mux, "frames-dropped");
    rt.out = ti::test::stat_uint(mux, "frames-out");
  }

  EXPECT_EQ(rt.dropped, 0u);
  EXPECT_EQ(rt.out, guint64(frames));
  const ti::gst::ClusterStreamInfo a =
      ti::gst::parse_cluster_caps(gst_sample_get_caps(rt.direct[0]));
  const ti::gst::ClusterStreamInfo b =
      ti::gst::parse_cluster_caps(gst_sample_get_caps(rt.round[0]));
  EXPECT_EQ(b.width, 321);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.framerate, b.framerate);
  EXPECT_EQ(a.cluster, b.cluster);
  EXPECT_EQ(b.cluster.cameras, rig321_.find(5)->cameras);
  for (int n = 0; n < frames; ++n) {
    GstBuffer* x = gst_sample_get_buffer(rt.direct[n]);
    GstBuffer* y = gst_sample_get_buffer(rt.round[n]);
    EXPECT_EQ(GST_BUFFER_PTS(x), GST_BUFFER_PTS(y));
    EXPECT_EQ(GST_BUFFER_DURATION(x), GST_BUFFER_DURATION(y));
    ASSERT_EQ(gst_buffer_n_memory(y), 4u);
    for (guint m = 0; m < 4; ++m)
      EXPECT_EQ(memory_bytes(x, m), memory_bytes(y, m)) << "frame " << n << " memory " << m;
  }
}

TEST_F(ClusterDemux, AFlushingSeekGoesThroughDemuxAndMux) {
  std::string desc = "tistudiosrc rig=" + rig320_path_.string() +
                     " ! ticlusterdemux name=d ticlustermux name=m rig=" + rig320_path_.string() +
                     " ! appsink name=round sync=false max-buffers=2";
  for (const char* s : kRoleSuffix)
    desc += std::string(" d.src_") + s + " ! queue ! m.sink_" + s;
  Pipeline p(desc);
  ASSERT_TRUE(p);
  ASSERT_NE(p.set_state(GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
  ASSERT_EQ(gst_element_get_state(p.get(), nullptr, nullptr, 60 * GST_SECOND),
            GST_STATE_CHANGE_SUCCESS);
  ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
  for (int n = 0; n < 3; ++n) {
    GstSample* s = p.pull_sample("round", 60 * GST_SECOND);
    ASSERT_TRUE(s);
    EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(s)), frame_time(n));
    gst_sample_unref(s);
  }
  ASSERT_TRUE(gst_element_seek_simple(p.get(), GST_FORMAT_TIME,
                                      GstSeekFlags(GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE),
                                      2 * GST_SECOND));
  GstSample* s = p.pull_sample("round", 60 * GST_SECOND);
  ASSERT_TRUE(s);
  // The first frame after the flush is the frame at 2 s, in a segment that starts there.
  EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(s)), 2 * GST_SECOND);
  EXPECT_EQ(gst_sample_get_segment(s)->start, 2 * GST_SECOND);
  gst_sample_unref(s);
  s = p.pull_sample("round", 60 * GST_SECOND);
  ASSERT_TRUE(s);
  EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(s)), frame_time(31));
  gst_sample_unref(s);
  EXPECT_EQ(ti::test::stat_uint(p.element("m"), "frames-dropped"), 0u);
}
