// tifuse through GstHarness (one harness per input, the test clock for live timeouts) and a
// pipeline of studio sources.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "core/rig.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/timing.h"
#include "io/rig_file.h"
#include "studio/studio_rig.h"

namespace {

using ti::gst::BufferPtr;
using ti::test::ElementBus;
using ti::test::Harness;
using ti::test::ObjectPtr;
using ti::test::Pipeline;
using ti::test::stat_uint;

constexpr int kWidth = 32, kHeight = 24;

GstClockTime frame_time(int n) {
  return gst_util_uint64_scale(n, GST_SECOND, 15);
}

const ti::core::Rig& small_rig() {
  static const ti::core::Rig rig = ti::studio::make_studio_rig({kWidth, kHeight, 12, 2.0});
  return rig;
}

std::string rgbd_caps(int cluster) {
  ti::gst::ClusterStreamInfo info;
  info.width = kWidth;
  info.height = kHeight;
  info.framerate = {15, 1};
  info.cluster = small_rig().clusters[cluster];
  GstCaps* caps = ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, info);
  g_autofree char* text = gst_caps_to_string(caps);
  gst_caps_unref(caps);
  return text;
}

// Depth 2 m (the workspace centre, seen from the rig's circle) on `valid` pixels, colour from
// the cluster id.
GstBuffer* rgbd_buffer(int cluster, GstClockTime pts, int valid = kWidth * kHeight) {
  const std::size_t pixels = std::size_t(kWidth) * kHeight;
  std::vector<std::uint16_t> depth(pixels, 0);
  for (int i = 0; i < valid && std::size_t(i) < pixels; ++i)
    depth[i] = 2000;
  std::vector<std::uint8_t> colour(3 * pixels, std::uint8_t(10 * cluster));
  GstBuffer* b = gst_buffer_new();
  gst_buffer_append_memory(
      b, gst_memory_new_wrapped(GST_MEMORY_FLAG_READONLY, g_memdup2(depth.data(), 2 * pixels),
                                2 * pixels, 0, 2 * pixels, nullptr, g_free));
  gst_buffer_append_memory(
      b, gst_memory_new_wrapped(GST_MEMORY_FLAG_READONLY, g_memdup2(colour.data(), 3 * pixels),
                                3 * pixels, 0, 3 * pixels, nullptr, g_free));
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = frame_time(1);
  return b;
}

// A tifuse with a harness per input; input 0's harness also receives the output.
class FuseHarness {
 public:
  FuseHarness(int inputs, bool live, const std::string& extra = "voxel-size=0 crop-box=\"\"")
      : element_(gst_parse_launch(("tifuse " + extra).c_str(), nullptr)), bus_(element_.get()) {
    EXPECT_TRUE(element_);
    for (int i = 0; i < inputs; ++i)
      add_input(i, live);
  }

  // A new input (request pad) for `cluster`, playing.
  void add_input(int cluster, bool live) {
    auto h = std::make_unique<Harness>(element_.get(), "sink_%u", h_.empty() ? "src" : nullptr);
    if (h_.empty()) {
      GstTestClock* clock = gst_harness_get_testclock(h->get());
      gst_element_set_clock(element_.get(), GST_CLOCK(clock));
      gst_object_unref(clock);
    }
    gst_harness_set_live(h->get(), live);
    h->play();
    h->set_src_caps(rgbd_caps(cluster));
    h_.push_back(std::move(h));
    clusters_.push_back(cluster);
  }
  // Releases input i's pad (i > 0: input 0's harness receives the output). Tearing a harness
  // down releases the request pad it made.
  void release_input(std::size_t i) {
    ASSERT_GT(i, 0u);
    const guint pads = element_->numsinkpads;
    h_[i].reset();
    EXPECT_EQ(element_->numsinkpads, pads - 1);
  }

  GstHarness* out() { return h_[0]->get(); }
  GstHarness* in(std::size_t i) { return h_[i]->get(); }
  GstElement* element() { return element_.get(); }
  GstFlowReturn push(std::size_t i, int n, GstClockTimeDiff offset = 0) {
    return push_at(i, GstClockTime(GstClockTimeDiff(frame_time(n)) + offset));
  }
  GstFlowReturn push_at(std::size_t i, GstClockTime pts) {
    return h_[i]->push(rgbd_buffer(clusters_[i], pts));
  }
  // Every output buffer until the EOS (the inputs have ended).
  std::vector<BufferPtr> pull_until_eos() {
    std::vector<BufferPtr> out;
    for (;;) {
      GstEvent* e = gst_harness_pull_event(this->out());
      if (!e)
        return out;
      const bool eos = GST_EVENT_TYPE(e) == GST_EVENT_EOS;
      gst_event_unref(e);
      if (eos)
        break;
    }
    while (GstBuffer* b = gst_harness_try_pull(this->out()))
      out.emplace_back(b);
    return out;
  }
  void push_all(int n) {
    for (std::size_t i = 0; i < h_.size(); ++i) {
      if (h_[i]) {
        ASSERT_EQ(push(i, n), GST_FLOW_OK);
      }
    }
  }
  guint64 stat(const std::string& field) { return stat_uint(element_.get(), field.c_str()); }
  bool wait_stat(const std::string& field, guint64 value) {
    return ti::test::wait_stat(element_.get(), field.c_str(), value);
  }
  std::vector<std::string> warnings() { return bus_.warnings(); }
  // The first error (waits up to 10 s: the aggregator's thread posts it).
  std::string error() { return bus_.error(10 * GST_SECOND); }

 private:
  ObjectPtr<GstElement> element_;
  ElementBus bus_;
  std::vector<std::unique_ptr<Harness>> h_;
  std::vector<int> clusters_;
};

// Clusters present in a fused cloud, and its point count.
std::multiset<int> clusters_of(GstBuffer* cloud, std::size_t* points = nullptr) {
  const ti::core::PointCloud c = ti::gst::cloud_from_buffer(cloud);
  EXPECT_TRUE(c.has_cluster());
  std::multiset<int> ids;
  std::set<int> seen;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (seen.insert(c.cluster(i)).second)
      ids.insert(c.cluster(i));
  if (points)
    *points = c.size();
  return ids;
}

}  // namespace

TEST(Fuse, EveryClustersPixelsBecomePointsLabelledWithTheCluster) {
  FuseHarness f(3, false);
  for (int n = 0; n < 3; ++n)
    f.push_all(n);
  for (int n = 0; n < 3; ++n) {
    GstBuffer* out = gst_harness_pull(f.out());
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    EXPECT_EQ(GST_BUFFER_DURATION(out), frame_time(1));
    EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT), n == 0);
    std::size_t points = 0;
    EXPECT_EQ(clusters_of(out, &points), (std::multiset<int>{0, 1, 2}));
    EXPECT_EQ(points, 3u * kWidth * kHeight);
    gst_buffer_unref(out);
  }
  // The output caps: the frame rate, and the three inputs' reference cameras as `views`, in
  // cluster order.
  GstCaps* caps = gst_pad_get_current_caps(f.out()->sinkpad);
  EXPECT_EQ(ti::gst::parse_framerate(caps), (ti::gst::Framerate{15, 1}));
  const std::vector<ti::core::Camera> views = ti::gst::parse_cloud_views(caps);
  ASSERT_EQ(views.size(), 3u);
  for (int c = 0; c < 3; ++c)
    EXPECT_TRUE(views[std::size_t(c)] ==
                small_rig().clusters[std::size_t(c)].camera(ti::core::CameraRole::kReference));
  gst_caps_unref(caps);
  EXPECT_EQ(f.stat("frames"), 3u);
  EXPECT_EQ(f.stat("missing"), 0u);
  EXPECT_EQ(f.stat("frames-sink_1"), 3u);
}

TEST(Fuse, TheVoxelMergeAndTheCropBoxApply) {
  const std::size_t all = 3 * kWidth * kHeight;
  FuseHarness merged(3, false, "voxel-size=0.1 crop-box=\"\"");
  merged.push_all(0);
  GstBuffer* out = gst_harness_pull(merged.out());
  std::size_t points = 0;
  clusters_of(out, &points);
  gst_buffer_unref(out);
  EXPECT_GT(points, 0u);
  EXPECT_LT(points, all * 2 / 3);

  FuseHarness boxed(3, false, "voxel-size=0 crop-box=\"-0.5,0,-0.5,0.5,2.5,0.5\"");
  boxed.push_all(0);
  out = gst_harness_pull(boxed.out());
  const ti::core::PointCloud c = ti::gst::cloud_from_buffer(out);
  gst_buffer_unref(out);
  EXPECT_GT(c.size(), 0u);
  EXPECT_LT(c.size(), all);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f q = c.position(i);
    ASSERT_TRUE(std::abs(q.x()) <= 0.5f && std::abs(q.z()) <= 0.5f && q.y() >= 0 && q.y() <= 2.5f);
  }

  FuseHarness away(3, false, "voxel-size=0 crop-box=\"10,10,10,11,11,11\"");
  away.push_all(0);
  out = gst_harness_pull(away.out());
  EXPECT_EQ(gst_buffer_get_size(out), ti::gst::cloud_layout_bytes(0, true));
  gst_buffer_unref(out);
  EXPECT_EQ(away.stat("frames"), 1u);
}

TEST(Fuse, FramesGoToTheNearestCaptureInstantWithinTheTolerance) {
  // The tolerance is half a frame at 15 fps: 33 ms.
  FuseHarness f(2, false);
  f.push_all(0);
  ASSERT_EQ(f.push(0, 1), GST_FLOW_OK);
  ASSERT_EQ(f.push(1, 1, 20 * GST_MSECOND), GST_FLOW_OK);  // 20 ms late: the same instant
  for (int n = 0; n < 2; ++n) {
    GstBuffer* out = gst_harness_pull(f.out());
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1}));
    gst_buffer_unref(out);
  }
  // 40 ms late: input 1 misses instant 2, and its frame is nearest to instant 3 (27 ms before
  // it), where it is fused alone (input 0 has ended).
  ASSERT_EQ(f.push(0, 2), GST_FLOW_OK);
  ASSERT_EQ(f.push(1, 2, 40 * GST_MSECOND), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(f.in(0), gst_event_new_eos()));
  GstBuffer* out = gst_harness_pull(f.out());
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(2));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0}));
  gst_buffer_unref(out);
  out = gst_harness_pull(f.out());
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(3));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{1}));
  gst_buffer_unref(out);
  EXPECT_EQ(f.stat("missing-sink_1"), 1u);
  EXPECT_EQ(f.stat("missing-sink_0"), 0u);  // it had ended
}

// Clusters whose clocks are off by more than the tolerance from each other (one 25 ms ahead,
// one 25 ms behind: 50 ms apart) are each within the tolerance of the instant, and are fused
// there: one cloud per instant, every cluster in it, the PTS on the instants.
TEST(Fuse, ClustersOffTheirInstantsInBothDirectionsGiveOneCloudPerInstant) {
  FuseHarness f(3, false);
  constexpr int kFrames = 8;
  for (int n = 1; n <= kFrames; ++n) {
    ASSERT_EQ(f.push(0, n), GST_FLOW_OK);
    ASSERT_EQ(f.push(1, n, 25 * GST_MSECOND), GST_FLOW_OK);
    ASSERT_EQ(f.push(2, n, -25 * GST_MSECOND), GST_FLOW_OK);
  }
  for (std::size_t i = 0; i < 3; ++i)
    ASSERT_TRUE(gst_harness_push_event(f.in(i), gst_event_new_eos()));
  for (int n = 1; n <= kFrames; ++n) {
    GstBuffer* out = gst_harness_pull(f.out());
    ASSERT_TRUE(out);
    // The instants follow the median cluster, which is on time.
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n)) << n;
    EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1, 2})) << n;
    gst_buffer_unref(out);
  }
  EXPECT_EQ(f.stat("frames"), guint64(kFrames));
  EXPECT_EQ(f.stat("late") + f.stat("unmatched") + f.stat("missing"), 0u);
}

// A cluster whose clock runs 10 % slow drifts off the instants: while within the tolerance it
// is fused at the nearest instant; its frames that fall between two instants, or come a second
// time for one, are dropped and counted, never fused on their own: every instant once.
TEST(Fuse, ADriftingClusterNeverGivesAnInstantTwice) {
  // The latency lets the inputs' queues hold half a second, so that this one thread can push
  // every input (cluster 2 gets up to 0.2 s ahead of the others).
  FuseHarness f(3, false, "voxel-size=0 crop-box=\"\" tolerance=20000000 latency=500000000");
  constexpr int kFrames = 30;
  guint64 drifting = 0;  // cluster 2's frames (those within the others' time span)
  for (int n = 0; n < kFrames; ++n) {
    ASSERT_EQ(f.push(0, n), GST_FLOW_OK);
    ASSERT_EQ(f.push(1, n), GST_FLOW_OK);
    const GstClockTime t = frame_time(n) + frame_time(n) / 10;
    if (t < frame_time(kFrames - 1)) {
      ASSERT_EQ(f.push_at(2, t), GST_FLOW_OK);
      ++drifting;
    }
  }
  for (std::size_t i = 0; i < 3; ++i)
    ASSERT_TRUE(gst_harness_push_event(f.in(i), gst_event_new_eos()));
  // Cluster 2's frame n is at 1.1 n / 15 s: within 20 ms of the instant nearest to it, or
  // between two.
  std::set<GstClockTime> instants;
  guint64 with_drifting = 0;
  for (const BufferPtr& out : f.pull_until_eos()) {
    const GstClockTime pts = GST_BUFFER_PTS(out.get());
    EXPECT_TRUE(instants.insert(pts).second) << "instant " << pts << " twice";
    const guint64 n = gst_util_uint64_scale_round(pts, 15, GST_SECOND);
    EXPECT_EQ(pts, frame_time(int(n))) << "not a capture instant";
    const std::multiset<int> ids = clusters_of(out.get());
    EXPECT_EQ(ids.count(0) + ids.count(1), 2u) << n;
    with_drifting += ids.count(2);
  }
  EXPECT_EQ(instants.size(), std::size_t(kFrames));
  EXPECT_EQ(f.stat("frames-sink_2"), with_drifting);
  EXPECT_EQ(with_drifting + f.stat("late-sink_2") + f.stat("unmatched-sink_2"), drifting);
  EXPECT_GT(f.stat("unmatched-sink_2"), 0u);
}

TEST(Fuse, LiveAStalledClusterNeverStallsTheOthers) {
  FuseHarness f(3, true, "voxel-size=0 crop-box=\"\" latency=5000000");
  f.push_all(0);
  GstBuffer* out = gst_harness_pull(f.out());
  // Latency: upstream's (0) + the tolerance (half a frame, once the caps gave the frame rate)
  // + the latency property.
  EXPECT_EQ(gst_harness_query_latency(f.out()), frame_time(1) / 2 + 5 * GST_MSECOND);
  ASSERT_TRUE(out);
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1, 2}));
  gst_buffer_unref(out);
  // Input 2 stops without an EOS (its sender died): every frame waits until its deadline, then
  // goes out with clusters 0 and 1.
  for (int n = 1; n < 5; ++n) {
    ASSERT_EQ(f.push(0, n), GST_FLOW_OK);
    ASSERT_EQ(f.push(1, n), GST_FLOW_OK);
    ASSERT_TRUE(gst_harness_crank_single_clock_wait(f.out()));
    out = gst_harness_pull(f.out());
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1}));
    gst_buffer_unref(out);
  }
  EXPECT_EQ(f.stat("missing-sink_2"), 4u);
  EXPECT_EQ(f.stat("missing-sink_0"), 0u);
  const std::vector<std::string> w = f.warnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("cluster 2 (sink_2)"), std::string::npos) << w[0];
  // It comes back: a frame older than the last fused one is late and dropped; a current one
  // joins.
  ASSERT_EQ(f.push(2, 3), GST_FLOW_OK);
  f.push_all(5);
  out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(5));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1, 2}));
  gst_buffer_unref(out);
  EXPECT_EQ(f.stat("late-sink_2"), 1u);
}

// A cluster late past the deadline: its instant goes out once without it (counted missing),
// and its frame, when it comes, is dropped (counted late) instead of making a second cloud.
TEST(Fuse, LiveALateClustersInstantGoesOutOnceWithoutIt) {
  FuseHarness f(3, true);
  f.push_all(0);
  gst_buffer_unref(gst_harness_pull(f.out()));
  ASSERT_EQ(f.push(0, 1), GST_FLOW_OK);
  ASSERT_EQ(f.push(1, 1), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_crank_single_clock_wait(f.out()));
  GstBuffer* out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(1));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1}));
  gst_buffer_unref(out);
  ASSERT_EQ(f.push(2, 1), GST_FLOW_OK);  // past its deadline
  f.push_all(2);
  out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(2));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1, 2}));
  gst_buffer_unref(out);
  EXPECT_EQ(gst_harness_buffers_in_queue(f.out()), 0u);
  EXPECT_EQ(f.stat("frames"), 3u);
  EXPECT_EQ(f.stat("missing-sink_2"), 1u);
  EXPECT_EQ(f.stat("late-sink_2"), 1u);
  EXPECT_EQ(f.stat("missing-sink_0") + f.stat("late-sink_0") + f.stat("unmatched"), 0u);
}

TEST(Fuse, LiveNoFrameAtAllMovesTheDeadlineOn) {
  FuseHarness f(2, true);
  f.push_all(0);
  GstBuffer* out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  gst_buffer_unref(out);
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(gst_harness_crank_single_clock_wait(f.out()));
    ASSERT_TRUE(f.wait_stat("missing-sink_1", guint64(i)));
  }
  EXPECT_EQ(gst_harness_buffers_in_queue(f.out()), 0u);
  f.push_all(4);
  out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(4));
  gst_buffer_unref(out);
}

TEST(Fuse, LivePadsAddedAndReleasedWhilePlaying) {
  FuseHarness f(2, true);
  f.push_all(0);
  GstBuffer* out = gst_harness_pull(f.out());
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1}));
  gst_buffer_unref(out);
  // A third cluster joins.
  f.add_input(7, true);
  f.push_all(1);
  out = gst_harness_pull(f.out());
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 1, 7}));
  gst_buffer_unref(out);
  // The second leaves: not missing, simply gone.
  f.release_input(1);
  f.push_all(2);
  out = gst_harness_pull(f.out());
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(2));
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0, 7}));
  gst_buffer_unref(out);
  EXPECT_EQ(f.stat("missing"), 0u);
  EXPECT_TRUE(f.warnings().empty());
}

TEST(Fuse, AllInputsEndedEndsTheStream) {
  FuseHarness f(2, false);
  f.push_all(0);
  gst_buffer_unref(gst_harness_pull(f.out()));
  // Input 1 ends first: input 0's frames go on alone, and nothing is missing.
  ASSERT_TRUE(gst_harness_push_event(f.in(1), gst_event_new_eos()));
  ASSERT_EQ(f.push(0, 1), GST_FLOW_OK);
  GstBuffer* out = gst_harness_pull(f.out());
  EXPECT_EQ(clusters_of(out), (std::multiset<int>{0}));
  gst_buffer_unref(out);
  ASSERT_TRUE(gst_harness_push_event(f.in(0), gst_event_new_eos()));
  bool eos = false;
  for (int i = 0; i < 20 && !eos; ++i) {
    GstEvent* e = gst_harness_pull_event(f.out());
    if (!e)
      break;
    eos = GST_EVENT_TYPE(e) == GST_EVENT_EOS;
    gst_event_unref(e);
  }
  EXPECT_TRUE(eos);
  EXPECT_EQ(f.stat("frames"), 2u);
  EXPECT_EQ(f.stat("missing"), 0u);
}

TEST(Fuse, WrongCapsOrABrokenBufferIsAnErrorNamingThePad) {
  {
    FuseHarness f(1, false);
    GstHarness* h = f.out();
    gst_harness_set_src_caps_str(h,
                                 "video/x-ti-rgbd, width=(int)32, height=(int)24, "
                                 "framerate=(fraction)15/1, cluster=(int)0");
    const std::string e = f.error();
    EXPECT_NE(e.find("sink_0: caps field 'calib-reference': missing"), std::string::npos) << e;
  }
  {
    FuseHarness f(1, false);
    GstBuffer* b = gst_buffer_new_allocate(nullptr, 100, nullptr);
    GST_BUFFER_PTS(b) = 0;
    gst_harness_push(f.out(), b);  // queued: the error comes from the aggregator's thread
    const std::string e = f.error();
    EXPECT_NE(e.find("sink_0: a video/x-ti-rgbd buffer of 32x24 needs two memories"),
              std::string::npos)
        << e;
  }
}

TEST(Fuse, ABadCropBoxFailsTheStartNamingTheProblem) {
  const std::string e =
      ti::test::pipeline_error("tistudiosrc output=rgbd ! tifuse crop-box=\"1,2,3\" ! fakesink");
  EXPECT_NE(e.find("crop box '1,2,3': needs six comma-separated numbers"), std::string::npos) << e;
  // A good value after a bad one is used.
  GstElement* f = gst_element_factory_make("tifuse", nullptr);
  g_object_set(f, "crop-box", "0,0", nullptr);
  g_object_set(f, "crop-box", "0,0,0,1,1,1", nullptr);
  gchar* text = nullptr;
  g_object_get(f, "crop-box", &text, nullptr);
  EXPECT_STREQ(text, "0,0,0,1,1,1");
  g_free(text);
  EXPECT_EQ(gst_element_set_state(f, GST_STATE_PAUSED), GST_STATE_CHANGE_SUCCESS);
  gst_element_set_state(f, GST_STATE_NULL);
  gst_object_unref(f);
}

// By default the crop box is the workspace of the inputs' rig, which their caps carry: a rig
// file whose workspace holds only the performer's middle crops the rest away; crop-box="" keeps
// everything.
TEST(Fuse, TheDefaultCropBoxIsTheRigsWorkspace) {
  ti::core::Rig rig = ti::studio::make_studio_rig({});
  rig.workspace = ti::core::Workspace{{-0.1, 0.8, -0.1}, {0.1, 1.2, 0.1}};
  const std::string rig_path = ti::test::temp_path("fuse-workspace-rig.yaml");
  ti::io::save_rig(rig, rig_path);
  auto cropped_mean = [&](const std::string& fuse) {
    GError* err = nullptr;
    GstElement* p =
        gst_parse_launch(("tistudiosrc output=rgbd num-buffers=2 calibration=" + rig_path + " ! " +
                          fuse + " ! fakesink")
                             .c_str(),
                         &err);
    EXPECT_TRUE(p && !err);
    gst_element_set_state(p, GST_STATE_PLAYING);
    GstBus* bus = gst_element_get_bus(p);
    GstMessage* m = gst_bus_timed_pop_filtered(bus, 60 * GST_SECOND,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
    EXPECT_TRUE(m && GST_MESSAGE_TYPE(m) == GST_MESSAGE_EOS);
    if (m)
      gst_message_unref(m);
    GstElement* f = gst_bin_get_by_name(GST_BIN(p), "f");
    GstStructure* stats = nullptr;
    g_object_get(f, "stats", &stats, nullptr);
    double v = -1;
    gst_structure_get_double(stats, "cropped-mean", &v);
    gst_structure_free(stats);
    gchar* crop = nullptr;
    g_object_get(f, "crop-box", &crop, nullptr);
    const std::string text = crop ? crop : "(null)";
    g_free(crop);
    gst_object_unref(f);
    gst_element_set_state(p, GST_STATE_NULL);
    gst_object_unref(bus);
    gst_object_unref(p);
    return std::make_pair(v, text);
  };
  const auto [by_rig, rig_text] = cropped_mean("tifuse name=f");
  EXPECT_EQ(rig_text, "rig");
  EXPECT_GT(by_rig, 1000);  // all of the performer but the middle
  const auto [none, none_text] = cropped_mean("tifuse name=f crop-box=\"\"");
  EXPECT_EQ(none_text, "");
  EXPECT_EQ(none, 0);
}

// A flushing seek: the clouds after it carry the new positions and reach the sink (the output
// segment starts at the seek position).
TEST(Fuse, AFlushingSeekGoesOnFromTheNewPosition) {
  Pipeline p(
      "tifuse name=f ! appsink name=out sync=false "
      "tistudiosrc cluster=0 output=rgbd num-buffers=60 ! queue ! f.sink_0 "
      "tistudiosrc cluster=6 output=rgbd num-buffers=60 ! queue ! f.sink_1");
  ASSERT_TRUE(p);
  p.set_state(GST_STATE_PAUSED);
  ASSERT_EQ(gst_element_get_state(p.get(), nullptr, nullptr, 30 * GST_SECOND),
            GST_STATE_CHANGE_SUCCESS);
  ASSERT_TRUE(gst_element_seek_simple(p.get(), GST_FORMAT_TIME,
                                      GstSeekFlags(GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE),
                                      2 * GST_SECOND));
  p.play();
  int n = 0;
  for (; n < 5; ++n) {
    GstSample* sample = p.pull_sample("out");
    ASSERT_TRUE(sample) << "sample " << n;
    GstBuffer* b = gst_sample_get_buffer(sample);
    const GstSegment* seg = gst_sample_get_segment(sample);
    EXPECT_GE(GST_BUFFER_PTS(b), 2 * GST_SECOND) << n;
    EXPECT_LT(GST_BUFFER_PTS(b), 3 * GST_SECOND) << n;
    EXPECT_EQ(seg->start, 2 * GST_SECOND);
    EXPECT_TRUE(gst_segment_clip(seg, GST_FORMAT_TIME, GST_BUFFER_PTS(b), GST_BUFFER_PTS(b) + 1,
                                 nullptr, nullptr));
    EXPECT_EQ(clusters_of(b), (std::multiset<int>{0, 6}));
    gst_sample_unref(sample);
  }
  EXPECT_EQ(p.error(), "");
}

// Twelve studio sources of ground truth through tifuse's defaults: about 75,000 points from all
// twelve clusters, inside the workspace.
TEST(Fuse, TwelveStudioClustersOfGroundTruth) {
  std::string desc = "tifuse name=f ! appsink name=out sync=false";
  for (int i = 0; i < 12; ++i)
    desc += " tistudiosrc cluster=" + std::to_string(i) +
            " output=rgbd num-buffers=2 ! queue ! "
            "f.sink_" +
            std::to_string(i);
  Pipeline p(desc);
  ASSERT_TRUE(p);
  p.play();
  int frames = 0;
  for (;;) {
    GstSample* sample = p.pull_sample("out");
    if (!sample)
      break;
    const ti::core::PointCloud c = ti::gst::cloud_from_buffer(gst_sample_get_buffer(sample));
    EXPECT_GT(c.size(), 65000u);
    EXPECT_LT(c.size(), 90000u);
    std::set<int> ids;
    for (std::size_t i = 0; i < c.size(); ++i) {
      ids.insert(c.cluster(i));
      const Eigen::Vector3f q = c.position(i);
      ASSERT_TRUE(q.x() >= -1 && q.x() <= 1 && q.y() >= 0 && q.y() <= 2.5 && q.z() >= -1 &&
                  q.z() <= 1);
    }
    EXPECT_EQ(ids.size(), 12u);
    ++frames;
    gst_sample_unref(sample);
  }
  EXPECT_EQ(frames, 2);
  EXPECT_EQ(p.error(), "");
}

// Twelve live studio sources, as a triggered rig: every source stamps frame n at n / rate of the
// running time whatever its start-up, so tifuse gives each capture instant once (a source slow
// to start is fused without while it is late, then with), never twice, and on the frame grid.
TEST(Fuse, TwelveLiveSourcesGiveEachCaptureInstantOnce) {
  constexpr int kFrames = 30;
  std::string desc = "tifuse name=f ! appsink name=out sync=false";
  for (int i = 0; i < 12; ++i)
    desc += " tistudiosrc cluster=" + std::to_string(i) +
            " output=rgbd is-live=true num-buffers=" + std::to_string(kFrames) +
            " ! queue ! f.sink_" + std::to_string(i);
  Pipeline p(desc);
  ASSERT_TRUE(p);
  p.play();
  std::set<GstClockTime> instants;
  int clouds = 0;
  while (GstSample* sample = p.pull_sample("out", 30 * GST_SECOND)) {
    GstBuffer* b = gst_sample_get_buffer(sample);
    const GstClockTime pts = GST_BUFFER_PTS(b);
    EXPECT_TRUE(instants.insert(pts).second) << "instant " << pts << " twice";
    const guint64 n = gst_util_uint64_scale_round(pts, 15, GST_SECOND);
    EXPECT_EQ(pts, gst_util_uint64_scale(n, GST_SECOND, 15)) << "not a capture instant";
    ++clouds;
    gst_sample_unref(sample);
  }
  // How many of them have every cluster depends on how long the sources take to start (the
  // machine's load): docs/fusion.md quotes it, this checks that none comes twice or off the grid.
  EXPECT_GT(clouds, 0);
  EXPECT_LE(clouds, kFrames);
  EXPECT_EQ(p.error(), "");
}

// Live sources whose clocks are off (one 25 ms ahead, one 20 ms behind and 0.2 % slow, one
// 2 % fast, 40 ms off by the end): each instant still once, and every skewed source's frames
// fused or counted, none making a cloud of its own. The instants follow the median source, which
// is on time; on a loaded machine the first ones may be placed while only a few sources have
// delivered, so a cloud is within the tolerance of the frame grid, one per grid instant.
TEST(Fuse, LiveSkewedSourcesStillGiveEachInstantOnce) {
  constexpr int kFrames = 30;
  const char* skews[] = {"",
                         "clock-offset=25000000",
                         "clock-offset=-20000000 clock-skew=-2000",
                         "clock-skew=20000",
                         "",
                         ""};
  std::string desc = "tifuse name=f ! appsink name=out sync=false";
  for (int i = 0; i < 6; ++i)
    desc += " tistudiosrc cluster=" + std::to_string(2 * i) +
            " output=rgbd is-live=true num-buffers=" + std::to_string(kFrames) + " " + skews[i] +
            " ! queue ! f.sink_" + std::to_string(i);
  Pipeline p(desc);
  ASSERT_TRUE(p);
  p.play();
  std::set<guint64> instants;
  while (GstSample* sample = p.pull_sample("out", 30 * GST_SECOND)) {
    const GstClockTime pts = GST_BUFFER_PTS(gst_sample_get_buffer(sample));
    const guint64 n = gst_util_uint64_scale_round(pts, 15, GST_SECOND);
    EXPECT_TRUE(instants.insert(n).second) << "instant " << n << " twice";
    const GstClockTime grid = gst_util_uint64_scale(n, GST_SECOND, 15);
    EXPECT_LE(pts > grid ? pts - grid : grid - pts, frame_time(1) / 2) << "off the instants";
    gst_sample_unref(sample);
  }
  EXPECT_GT(instants.size(), 0u);
  EXPECT_LE(instants.size(), std::size_t(kFrames + 1));
  ObjectPtr<GstElement> f(gst_bin_get_by_name(GST_BIN(p.get()), "f"));
  for (int i = 0; i < 6; ++i) {
    const std::string pad = "sink_" + std::to_string(i);
    EXPECT_EQ(stat_uint(f.get(), ("frames-" + pad).c_str()) +
                  stat_uint(f.get(), ("late-" + pad).c_str()) +
                  stat_uint(f.get(), ("unmatched-" + pad).c_str()),
              guint64(kFrames))
        << pad;
  }
  EXPECT_EQ(p.error(), "");
}

// ticlusterlinksrc: a sender's stream, its end, then a second sender's stream on the same port
// (port=0: a free one, kept), preceded by a flush so that the appsink takes it after the EOS.
TEST(ClusterLinkSrc, ListensAgainWhenItsSenderLeaves) {
  Pipeline rx("ticlusterlinksrc name=l port=0 ! appsink name=out sync=false");
  ASSERT_TRUE(rx);
  rx.play();
  GstElement* link = rx.element("l");
  int port = 0;
  for (int i = 0; i < 1000 && port == 0; ++i) {
    g_object_get(link, "current-port", &port, nullptr);
    if (port == 0)
      g_usleep(10000);
  }
  ASSERT_GT(port, 0);
  for (int frames : {3, 2}) {
    const std::string sender =
        "videotestsrc num-buffers=" + std::to_string(frames) +
        " ! video/x-raw,width=16,height=16 ! gdppay ! tcpclientsink host=127.0.0.1 port=" +
        std::to_string(port);
    // The second sender may come before the link listens again: it is refused, and tries again
    // as a new pipeline (a refused one's error would stay on its bus and end the next try too).
    Pipeline::Run run;
    for (int attempt = 0; attempt < 100; ++attempt) {
      Pipeline tx(sender);
      ASSERT_TRUE(tx);
      tx.play();
      run = tx.run_until_eos(30 * GST_SECOND);
      if (run.eos)
        break;
      g_usleep(50000);
    }
    ASSERT_TRUE(run.eos) << run.error;
    for (int n = 0; n < frames; ++n) {
      GstSample* sample = rx.pull_sample("out", 30 * GST_SECOND);
      ASSERT_TRUE(sample) << frames << " frames, frame " << n;
      EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(sample)),
                gst_util_uint64_scale(n, GST_SECOND, 30));
      gst_sample_unref(sample);
    }
  }
  guint64 connections = 0;
  g_object_get(link, "connections", &connections, nullptr);
  EXPECT_EQ(connections, 2u);
  // It listens again on the same port (once the last sender's connection is closed).
  int again = 0;
  for (int i = 0; i < 500 && again == 0; ++i) {
    g_object_get(link, "current-port", &again, nullptr);
    if (again == 0)
      g_usleep(10000);
  }
  EXPECT_EQ(again, port);
  EXPECT_EQ(rx.error(), "");
}

namespace {

// A passphrase file with `mode` in a fresh directory; removed with it.
class PassphraseFile {
 public:
  explicit PassphraseFile(const char* phrase, mode_t mode) {
    char dir[] = "/tmp/ti-link-XXXXXX";
    dir_ = mkdtemp(dir);
    path_ = dir_ + "/link.pass";
    FILE* f = fopen(path_.c_str(), "w");
    fprintf(f, "%s\n", phrase);
    fclose(f);
    chmod(path_.c_str(), mode);
  }
  ~PassphraseFile() {
    unlink(path_.c_str());
    rmdir(dir_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string dir_, path_;
};

// A UDP port for this process's SRT tests (below the ephemeral range).
int srt_test_port(int i) {
  return 30000 + int(getpid() % 1000) * 4 + i;
}

}  // namespace

// transport=srt needs a passphrase file (or insecure=true); a passphrase file needs srt.
TEST(ClusterLink, SettingsThatDoNotGoTogetherFailTheStart) {
  {
    Pipeline rx("ticlusterlinksrc transport=srt port=5100 ! fakesink");
    ASSERT_TRUE(rx);
    EXPECT_EQ(rx.play(), GST_STATE_CHANGE_FAILURE);
    EXPECT_NE(rx.error().find("transport=srt needs passphrase-file"), std::string::npos);
  }
  {
    Pipeline tx("fakesrc num-buffers=1 ! ticlusterlinksink passphrase-file=/nonexistent");
    ASSERT_TRUE(tx);
    EXPECT_EQ(tx.play(), GST_STATE_CHANGE_FAILURE);
    EXPECT_NE(tx.error().find("transport=tcp is not encrypted"), std::string::npos);
  }
}

// A passphrase file others may read is refused, naming the file; the passphrase is not in the
// error.
TEST(ClusterLink, APassphraseFileOpenToOthersIsRefused) {
  const PassphraseFile file("open-to-others-0123456789", 0644);
  for (const std::string element : {"ticlusterlinksrc", "ticlusterlinksink"}) {
    const std::string description =
        element == "ticlusterlinksrc"
            ? "ticlusterlinksrc transport=srt port=5100 passphrase-file=" + file.path() +
                  " ! fakesink"
            : "fakesrc num-buffers=1 ! ticlusterlinksink transport=srt port=5100 "
              "passphrase-file=" +
                  file.path();
    Pipeline p(description);
    ASSERT_TRUE(p);
    EXPECT_EQ(p.play(), GST_STATE_CHANGE_FAILURE) << element;
    const std::string error = p.error();
    EXPECT_NE(error.find(file.path() + ": the passphrase file is open to others"),
              std::string::npos)
        << element << ": " << error;
    EXPECT_EQ(error.find("open-to-others-0123456789"), std::string::npos) << error;
  }
}

// Over SRT with a passphrase, in one process: every buffer arrives with its timestamp, the
// sender's end mark ends the receiver's stream, and the receiver's close lets the sender end.
// With another passphrase, nothing arrives: the sender fails saying why, the receiver warns.
TEST(ClusterLink, SrtCarriesTheStreamAndRefusesAnotherPassphrase) {
  const PassphraseFile good("the-right-passphrase-42", 0600);
  const PassphraseFile wrong("another-passphrase-0000", 0600);
  const std::string port = std::to_string(srt_test_port(0));
  Pipeline rx("ticlusterlinksrc name=l transport=srt port=" + port +
              " passphrase-file=" + good.path() + " ! appsink name=out sync=false");
  ASSERT_TRUE(rx);
  rx.play();
  g_usleep(300000);  // until it listens
  {
    Pipeline tx(
        "videotestsrc num-buffers=2 ! video/x-raw,width=16,height=16 ! "
        "ticlusterlinksink transport=srt port=" +
        port + " passphrase-file=" + wrong.path());
    ASSERT_TRUE(tx);
    tx.play();
    const Pipeline::Run run = tx.run_until_eos(30 * GST_SECOND);
    EXPECT_FALSE(run.eos);
    EXPECT_NE(run.error.find("Incorrect passphrase"), std::string::npos) << run.error;
  }
  bool warned = false;
  for (int i = 0; i < 100 && !warned; ++i) {
    for (const std::string& w : rx.bus().warnings())
      warned |= w.find("most likely because its passphrase is not the one in " + good.path()) !=
                std::string::npos;
    if (!warned)
      g_usleep(50000);
  }
  EXPECT_TRUE(warned);
  Pipeline tx(
      "videotestsrc num-buffers=3 ! video/x-raw,width=16,height=16 ! "
      "ticlusterlinksink transport=srt port=" +
      port + " passphrase-file=" + good.path());
  ASSERT_TRUE(tx);
  tx.play();
  for (int n = 0; n < 3; ++n) {
    GstSample* sample = rx.pull_sample("out", 30 * GST_SECOND);
    ASSERT_TRUE(sample) << "frame " << n;
    EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(sample)),
              gst_util_uint64_scale(n, GST_SECOND, 30));
    gst_sample_unref(sample);
  }
  EXPECT_EQ(rx.pull_sample("out", 30 * GST_SECOND), nullptr);  // the end mark: EOS
  const Pipeline::Run run = tx.run_until_eos(30 * GST_SECOND);
  EXPECT_TRUE(run.eos) << run.error;
  guint64 connections = 0;
  g_object_get(rx.element("l"), "connections", &connections, nullptr);
  EXPECT_EQ(connections, 1u);
  EXPECT_EQ(rx.error(), "");
}
