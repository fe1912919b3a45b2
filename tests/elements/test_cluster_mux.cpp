// ticlustermux through GstHarness (one harness per input, the test clock for live timeouts) and
// small pipelines.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cluster_frames.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "core/rig.h"
#include "gst/caps.h"

using ti::test::Harness;
using ti::test::image;
using ti::test::kRoleSuffix;
using ti::test::memory_bytes;
using ti::test::Pipeline;
using ti::test::pipeline_error;
using ti::test::raw_buffer;
using ti::test::raw_caps;
using ti::test::temp_path;

namespace {

GstClockTime frame_time(int n) {
  return gst_util_uint64_scale(n, GST_SECOND, 15);
}
GstClockTime frame_duration(int n) {
  return frame_time(n + 1) - frame_time(n);
}

// A ticlustermux with a harness on each input; `in(0)` also receives the output.
class MuxHarness {
 public:
  MuxHarness(const std::filesystem::path& rig, int cluster, int width, int height, bool live,
             const std::string& extra = "")
      : width_(width),
        height_(height),
        element_(gst_parse_launch(("ticlustermux rig=" + rig.string() +
                                   " cluster=" + std::to_string(cluster) + " " + extra)
                                      .c_str(),
                                  nullptr)),
        bus_(element_.get()) {
    EXPECT_TRUE(element_);
    h_[0] = std::make_unique<Harness>(element_.get(), "sink_ref", "src");
    for (int r = 1; r < 4; ++r)
      h_[r] = std::make_unique<Harness>(element_.get(),
                                        (std::string("sink_") + kRoleSuffix[r]).c_str(), nullptr);
    // One clock for the element: the first harness's test clock.
    GstTestClock* clock = gst_harness_get_testclock(in(0));
    gst_element_set_clock(element_.get(), GST_CLOCK(clock));
    gst_object_unref(clock);
    for (int r = 0; r < 4; ++r) {
      gst_harness_set_live(in(r), live);
      h_[r]->play();
      h_[r]->set_src_caps(raw_caps(r, width, height));
    }
  }

  GstHarness* in(int role) { return h_[role]->get(); }
  GstElement* element() { return element_.get(); }

  // Pushes frame `n` of camera `role` at `pts`.
  GstFlowReturn push(int role, int n, GstClockTime pts) {
    return h_[role]->push(
        raw_buffer(role, width_, height_, image(role, width_, height_, n), pts, frame_duration(n)));
  }
  void push_all(int n) {
    for (int r = 0; r < 4; ++r)
      ASSERT_EQ(push(r, n, frame_time(n)), GST_FLOW_OK);
  }

  guint64 stat(const char* field) { return ti::test::stat_uint(element_.get(), field); }
  // Waits (up to 10 s) for a stats counter to reach `value`.
  bool wait_stat(const char* field, guint64 value) {
    return ti::test::wait_stat(element_.get(), field, value);
  }
  // The texts of the warnings or of the errors the element posted.
  std::vector<std::string> messages(GstMessageType type) {
    return type == GST_MESSAGE_WARNING ? bus_.warnings() : bus_.errors();
  }
  // Whether an EOS event reaches the output within 10 s (other events are skipped).
  bool output_eos() {
    for (int i = 0; i < 20; ++i) {
      GstEvent* e = gst_harness_pull_event(in(0));
      if (!e)
        return false;
      const bool eos = GST_EVENT_TYPE(e) == GST_EVENT_EOS;
      gst_event_unref(e);
      if (eos)
        return true;
    }
    return false;
  }

 private:
  int width_, height_;
  ti::test::ObjectPtr<GstElement> element_;
  ti::test::ElementBus bus_;
  std::array<std::unique_ptr<Harness>, 4> h_;
};

class ClusterMux : public ::testing::Test {
 protected:
  void SetUp() override { rig_ = ti::test::write_rig(rig_path_, 321, 240); }
  void TearDown() override { std::filesystem::remove(rig_path_); }
  std::filesystem::path rig_path_ = temp_path("mux-rig.yaml");
  ti::core::Rig rig_;
};

}  // namespace

TEST_F(ClusterMux, FourTightlyPackedMemoriesAndTheRigsCalibrationInTheCaps) {
  // 321 pixels: raw video rows are 324 (GRAY8) and 964 (RGB) bytes apart.
  MuxHarness m(rig_path_, 3, 321, 240, false);
  for (int n = 0; n < 2; ++n)
    m.push_all(n);
  for (int n = 0; n < 2; ++n) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out);
    ASSERT_EQ(gst_buffer_n_memory(out), 4u);
    for (int r = 0; r < 4; ++r)
      EXPECT_EQ(memory_bytes(out, r), image(r, 321, 240, n)) << "frame " << n << " camera " << r;
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    EXPECT_EQ(GST_BUFFER_DURATION(out), frame_duration(n));
    EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT), n == 0);
    gst_buffer_unref(out);
  }
  g_autoptr(GstCaps) caps = gst_pad_get_current_caps(m.in(0)->sinkpad);
  const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(caps);
  EXPECT_EQ(info.width, 321);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.framerate, (ti::gst::Framerate{15, 1}));
  EXPECT_EQ(info.cluster.id, 3);
  EXPECT_EQ(info.cluster, *rig_.find(3));  // bit for bit
  EXPECT_EQ(m.stat("frames-out"), 2u);
  EXPECT_EQ(m.stat("frames-dropped"), 0u);
}

TEST_F(ClusterMux, TightInputsAreSharedNotCopied) {
  const auto rig = temp_path("mux-rig-320.yaml");
  ti::test::write_rig(rig, 320, 240);
  MuxHarness m(rig, 0, 320, 240, false);
  std::array<GstBuffer*, 4> in{};
  for (int r = 0; r < 4; ++r) {
    in[r] = raw_buffer(r, 320, 240, image(r, 320, 240, 0), 0, frame_duration(0));
    gst_buffer_ref(in[r]);
    ASSERT_EQ(gst_harness_push(m.in(r), in[r]), GST_FLOW_OK);
  }
  GstBuffer* out = gst_harness_pull(m.in(0));
  ASSERT_TRUE(out);
  for (int r = 0; r < 4; ++r) {
    GstMapInfo a, b;
    ASSERT_TRUE(gst_buffer_map(in[r], &a, GST_MAP_READ));
    ASSERT_TRUE(gst_memory_map(gst_buffer_peek_memory(out, r), &b, GST_MAP_READ));
    EXPECT_EQ(a.data, b.data) << "camera " << r;
    gst_memory_unmap(gst_buffer_peek_memory(out, r), &b);
    gst_buffer_unmap(in[r], &a);
    gst_buffer_unref(in[r]);
  }
  gst_buffer_unref(out);
  std::filesystem::remove(rig);
}

TEST_F(ClusterMux, FramesWithinTheToleranceAreMatchedOthersDroppedAndCounted) {
  MuxHarness m(rig_path_, 0, 321, 240, false, "tolerance=10000000");
  // Frame 0: second 3 ms late, third 4 ms late, colour 9 ms late: all within 10 ms.
  ASSERT_EQ(m.push(0, 0, frame_time(0)), GST_FLOW_OK);
  ASSERT_EQ(m.push(1, 0, frame_time(0) + 3 * GST_MSECOND), GST_FLOW_OK);
  ASSERT_EQ(m.push(2, 0, frame_time(0) + 4 * GST_MSECOND), GST_FLOW_OK);
  ASSERT_EQ(m.push(3, 0, frame_time(0) + 9 * GST_MSECOND), GST_FLOW_OK);
  // Frame 1: the third camera 4 ms early (its next frame cannot be nearer: it lasts a frame).
  ASSERT_EQ(m.push(0, 1, frame_time(1)), GST_FLOW_OK);
  ASSERT_EQ(m.push(1, 1, frame_time(1)), GST_FLOW_OK);
  ASSERT_EQ(m.push(2, 1, frame_time(1) - 4 * GST_MSECOND), GST_FLOW_OK);
  ASSERT_EQ(m.push(3, 1, frame_time(1)), GST_FLOW_OK);
  // Frame 2: the colour camera 30 ms late: no match, the frame is dropped.
  ASSERT_EQ(m.push(0, 2, frame_time(2)), GST_FLOW_OK);
  ASSERT_EQ(m.push(1, 2, frame_time(2)), GST_FLOW_OK);
  ASSERT_EQ(m.push(2, 2, frame_time(2)), GST_FLOW_OK);
  ASSERT_EQ(m.push(3, 2, frame_time(2) + 30 * GST_MSECOND), GST_FLOW_OK);
  // Frame 3: the late colour frame is too old now; the colour frame 3 matches.
  m.push_all(3);
  // Frame 4: the second camera 11 ms late: dropped again.
  ASSERT_EQ(m.push(0, 4, frame_time(4)), GST_FLOW_OK);
  ASSERT_EQ(m.push(1, 4, frame_time(4) + 11 * GST_MSECOND), GST_FLOW_OK);
  ASSERT_EQ(m.push(2, 4, frame_time(4)), GST_FLOW_OK);
  ASSERT_EQ(m.push(3, 4, frame_time(4)), GST_FLOW_OK);
  for (int r = 0; r < 4; ++r)
    ASSERT_TRUE(gst_harness_push_event(m.in(r), gst_event_new_eos()));

  for (int n : {0, 1, 3}) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out) << "frame " << n;
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    for (int r = 0; r < 4; ++r)
      EXPECT_EQ(memory_bytes(out, r), image(r, 321, 240, n)) << "frame " << n << " camera " << r;
    // After a dropped frame the stream is discontinuous.
    EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT), n != 1);
    gst_buffer_unref(out);
  }
  EXPECT_TRUE(m.output_eos());
  EXPECT_EQ(gst_harness_buffers_in_queue(m.in(0)), 0u);
  EXPECT_EQ(m.stat("frames-out"), 3u);
  EXPECT_EQ(m.stat("frames-dropped"), 2u);
  EXPECT_EQ(m.stat("missing-colour"), 1u);
  EXPECT_EQ(m.stat("missing-second"), 1u);
  EXPECT_EQ(m.stat("missing-third"), 0u);
  // One warning, when the dropping started.
  const auto warnings = m.messages(GST_MESSAGE_WARNING);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("no frame from the colour camera within 0:00:00.010"),
            std::string::npos)
      << warnings[0];
}

TEST_F(ClusterMux, WhenACameraEndsItsFramesAreDroppedUntilTheReferenceEnds) {
  MuxHarness m(rig_path_, 0, 321, 240, false);
  for (int n = 0; n < 5; ++n) {
    for (int r = 0; r < 4; ++r) {
      if (r == 3 && n == 2) {
        ASSERT_TRUE(gst_harness_push_event(m.in(3), gst_event_new_eos()));
      }
      if (r == 3 && n >= 2)
        continue;
      ASSERT_EQ(m.push(r, n, frame_time(n)), GST_FLOW_OK);
    }
  }
  for (int r = 0; r < 3; ++r)
    ASSERT_TRUE(gst_harness_push_event(m.in(r), gst_event_new_eos()));
  for (int n = 0; n < 2; ++n) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    gst_buffer_unref(out);
  }
  EXPECT_TRUE(m.output_eos());
  EXPECT_EQ(gst_harness_buffers_in_queue(m.in(0)), 0u);
  EXPECT_EQ(m.stat("frames-out"), 2u);
  EXPECT_EQ(m.stat("frames-dropped"), 3u);
  EXPECT_EQ(m.stat("missing-colour"), 3u);
}

TEST_F(ClusterMux, AGapOnACameraIsAMissingFrame) {
  MuxHarness m(rig_path_, 0, 321, 240, false);
  m.push_all(0);
  for (int r = 0; r < 3; ++r)
    ASSERT_EQ(m.push(r, 1, frame_time(1)), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(m.in(3), gst_event_new_gap(frame_time(1), frame_duration(1))));
  m.push_all(2);
  for (int r = 0; r < 4; ++r)
    ASSERT_TRUE(gst_harness_push_event(m.in(r), gst_event_new_eos()));
  for (int n : {0, 2}) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    gst_buffer_unref(out);
  }
  EXPECT_TRUE(m.output_eos());
  EXPECT_EQ(m.stat("frames-dropped"), 1u);
  EXPECT_EQ(m.stat("missing-colour"), 1u);
  EXPECT_TRUE(m.messages(GST_MESSAGE_ERROR).empty());
}

TEST_F(ClusterMux, LiveAStalledCameraTimesOutItsFramesAreDroppedAndTheStreamEnds) {
  MuxHarness m(rig_path_, 0, 321, 240, true, "tolerance=10000000 latency=5000000");
  // Latency: the upstream's (0 here) + the tolerance + the latency property.
  EXPECT_EQ(gst_harness_query_latency(m.in(0)), 15 * GST_MSECOND);
  for (int n = 0; n < 3; ++n)
    m.push_all(n);
  for (int n = 0; n < 3; ++n) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(n));
    gst_buffer_unref(out);
  }
  // The colour camera stops without an EOS: each reference frame waits until its deadline on
  // the clock, then it is dropped.
  for (int n = 3; n < 6; ++n) {
    for (int r = 0; r < 3; ++r)
      ASSERT_EQ(m.push(r, n, frame_time(n)), GST_FLOW_OK);
    ASSERT_TRUE(gst_harness_crank_single_clock_wait(m.in(0)));
    ASSERT_TRUE(m.wait_stat("frames-dropped", guint64(n - 2))) << "frame " << n;
  }
  GstTestClock* clock = gst_harness_get_testclock(m.in(0));
  // Each deadline was the frame's time plus the latency.
  EXPECT_EQ(gst_clock_get_time(GST_CLOCK(clock)), frame_time(5) + 15 * GST_MSECOND);
  gst_object_unref(clock);
  for (int r = 0; r < 3; ++r)
    ASSERT_TRUE(gst_harness_push_event(m.in(r), gst_event_new_eos()));
  ASSERT_TRUE(gst_harness_crank_single_clock_wait(m.in(0)));
  EXPECT_TRUE(m.output_eos());
  EXPECT_EQ(gst_harness_buffers_in_queue(m.in(0)), 0u);
  EXPECT_EQ(m.stat("frames-out"), 3u);
  EXPECT_EQ(m.stat("frames-dropped"), 3u);
  EXPECT_EQ(m.stat("missing-colour"), 3u);
  EXPECT_EQ(m.stat("missing-second"), 0u);
  EXPECT_EQ(m.messages(GST_MESSAGE_WARNING).size(), 1u);
}

TEST_F(ClusterMux, LiveAStalledReferenceCameraIsCountedOncePerFrame) {
  MuxHarness m(rig_path_, 0, 321, 240, true, "tolerance=10000000");
  m.push_all(0);
  GstBuffer* out = gst_harness_pull(m.in(0));
  ASSERT_TRUE(out);
  gst_buffer_unref(out);
  // Nothing more from any camera: one timeout per frame period, nothing output.
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(gst_harness_crank_single_clock_wait(m.in(0)));
    ASSERT_TRUE(m.wait_stat("missing-reference", guint64(i)));
  }
  EXPECT_EQ(gst_harness_buffers_in_queue(m.in(0)), 0u);
  EXPECT_EQ(m.stat("frames-dropped"), 0u);
  // And the cameras come back: frame 4 is output.
  m.push_all(4);
  out = gst_harness_pull(m.in(0));
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(4));
  gst_buffer_unref(out);
}

TEST_F(ClusterMux, LiveAFrameAfterASkippedReferenceFrameGetsItsOwnDeadline) {
  MuxHarness m(rig_path_, 0, 321, 240, true, "tolerance=10000000");
  for (int n = 0; n < 2; ++n)
    m.push_all(n);
  for (int n = 0; n < 2; ++n) {
    GstBuffer* out = gst_harness_pull(m.in(0));
    ASSERT_TRUE(out);
    gst_buffer_unref(out);
  }
  // The reference camera skips frame 2; its frame 3 is there before frame 2's deadline passes,
  // the colour camera's frame 3 only after it.
  for (int r = 0; r < 3; ++r)
    ASSERT_EQ(m.push(r, 3, frame_time(3)), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_crank_single_clock_wait(m.in(0)));
  ASSERT_TRUE(m.wait_stat("missing-reference", 1));
  ASSERT_EQ(m.push(3, 3, frame_time(3)), GST_FLOW_OK);
  GstBuffer* out = gst_harness_pull(m.in(0));
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), frame_time(3));
  gst_buffer_unref(out);
  EXPECT_EQ(m.stat("frames-dropped"), 0u);
}

TEST_F(ClusterMux, AnInputOfTheWrongSizeIsRefusedNamingThePadAndTheCalibration) {
  const std::string e =
      pipeline_error("ticlustermux name=m rig=" + rig_path_.string() +
                     " cluster=3 ! fakesink "
                     "videotestsrc ! video/x-raw,format=GRAY8,width=321,height=240 ! m.sink_ref "
                     "videotestsrc ! video/x-raw,format=GRAY8,width=321,height=240 ! m.sink_second "
                     "videotestsrc ! video/x-raw,format=GRAY8,width=640,height=480 ! m.sink_third "
                     "videotestsrc ! video/x-raw,format=RGB,width=321,height=240 ! m.sink_colour");
  EXPECT_NE(e.find("sink_third: 640x480 but cluster 3's third camera is calibrated for 321x240"),
            std::string::npos)
      << e;
}

TEST_F(ClusterMux, UpstreamScalersAreOfferedTheRigsSize) {
  // No sizes in the pipeline: videoscale picks the calibrated size the mux prefers.
  Pipeline p("ticlustermux name=m rig=" + rig_path_.string() +
             " ! appsink name=out "
             "videotestsrc num-buffers=2 ! videoscale ! video/x-raw,format=GRAY8 ! m.sink_ref "
             "videotestsrc num-buffers=2 ! videoscale ! video/x-raw,format=GRAY8 ! m.sink_second "
             "videotestsrc num-buffers=2 ! videoscale ! video/x-raw,format=GRAY8 ! m.sink_third "
             "videotestsrc num-buffers=2 ! videoscale ! video/x-raw,format=RGB ! m.sink_colour");
  ASSERT_TRUE(p);
  p.play();
  GstSample* s = p.pull_sample("out");
  ASSERT_TRUE(s);
  const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(gst_sample_get_caps(s));
  EXPECT_EQ(info.width, 321);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.framerate, (ti::gst::Framerate{30, 1}));  // videotestsrc's default
  gst_sample_unref(s);
}

TEST_F(ClusterMux, AMissingOrBrokenRigFileOrAnUnknownClusterIsAnError) {
  const std::string inputs =
      " videotestsrc ! video/x-raw,format=GRAY8 ! m.sink_ref"
      " videotestsrc ! video/x-raw,format=GRAY8 ! m.sink_second"
      " videotestsrc ! video/x-raw,format=GRAY8 ! m.sink_third"
      " videotestsrc ! video/x-raw,format=RGB ! m.sink_colour";
  std::string e =
      pipeline_error("ticlustermux name=m rig=/nonexistent/lab.yaml ! fakesink" + inputs);
  EXPECT_NE(e.find("Cannot use the rig file"), std::string::npos) << e;
  EXPECT_NE(e.find("/nonexistent/lab.yaml"), std::string::npos) << e;

  const auto bad = temp_path("mux-bad-rig.yaml");
  std::ofstream(bad) << "%YAML:1.0\n---\nrig_version: 1\nclusters:\n  - { id: 0 }\n";
  e = pipeline_error("ticlustermux name=m rig=" + bad.string() + " ! fakesink" + inputs);
  EXPECT_NE(e.find("Cannot use the rig file"), std::string::npos) << e;
  EXPECT_NE(e.find(bad.filename().string()), std::string::npos) << e;
  std::filesystem::remove(bad);

  e = pipeline_error("ticlustermux name=m rig=" + rig_path_.string() + " cluster=12 ! fakesink" +
                     inputs);
  EXPECT_NE(e.find("cluster 12 is not in the rig"), std::string::npos) << e;

  e = pipeline_error("ticlustermux name=m ! fakesink" + inputs);
  EXPECT_NE(e.find("No rig file"), std::string::npos) << e;
}
