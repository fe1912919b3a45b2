// tistudiosrc through GstHarness and small pipelines. The plugin is found through
// GST_PLUGIN_PATH (set by meson test to the build tree).
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "core/rig.h"
#include "gst/caps.h"
#include "gst/pose_meta.h"
#include "io/rig_file.h"
#include "studio/studio_rig.h"

namespace {

using ti::test::buffer_bytes;
using ti::test::Harness;
using ti::test::memory_bytes;
using ti::test::pipeline_error;
using ti::test::temp_path;

}  // namespace

TEST(TiStudioSrc, DefaultsToFourImagesWithCalibrationInCapsAndThePoseMeta) {
  Harness h("tistudiosrc cluster=5");
  h.play();
  GstBuffer* b0 = h.pull();
  GstBuffer* b1 = gst_harness_pull(h.get());
  ASSERT_TRUE(b0 && b1);
  g_autoptr(GstCaps) caps = gst_pad_get_current_caps(h->sinkpad);
  const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(caps);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.framerate, (ti::gst::Framerate{15, 1}));
  EXPECT_EQ(info.cluster.id, 5);
  // The calibration in the caps is the studio rig's, exactly.
  const ti::core::Cluster expected = ti::studio::make_studio_rig().clusters[5];
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(info.cluster.cameras[i], expected.cameras[i]);

  ASSERT_EQ(gst_buffer_n_memory(b0), 4u);
  for (guint i = 0; i < 3; ++i)
    EXPECT_EQ(gst_buffer_peek_memory(b0, i)->size, 320u * 240);
  EXPECT_EQ(gst_buffer_peek_memory(b0, 3)->size, 3u * 320 * 240);
  EXPECT_EQ(GST_BUFFER_PTS(b0), 0u);
  EXPECT_EQ(GST_BUFFER_DURATION(b0), GST_SECOND / 15);
  EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(b0, GST_BUFFER_FLAG_DISCONT));
  EXPECT_EQ(GST_BUFFER_PTS(b1), GST_SECOND / 15);
  EXPECT_FALSE(GST_BUFFER_FLAG_IS_SET(b1, GST_BUFFER_FLAG_DISCONT));

  const ti::gst::PoseSample* p0 = ti::gst::get_pose_meta(b0);
  const ti::gst::PoseSample* p1 = ti::gst::get_pose_meta(b1);
  ASSERT_TRUE(p0 && p1);
  ASSERT_TRUE(p0->skeleton);
  EXPECT_EQ(p0->skeleton->size(), 17);
  EXPECT_EQ(p0->skeleton->links[4].name, "head");
  EXPECT_EQ(p0->joint_positions_m.size(), 17u);
  EXPECT_EQ(p0->link_transforms.size(), 17u);
  EXPECT_DOUBLE_EQ(p1->t_s, double(GST_BUFFER_PTS(b1)) / GST_SECOND);
  EXPECT_GT(p0->joint_positions_m[4].y(), 1.4);  // the head is up
  // The performer moves between frames.
  EXPECT_GT((p1->joint_positions_m[7] - p0->joint_positions_m[7]).norm(), 1e-4);
  // A copy keeps the meta.
  GstBuffer* copy = gst_buffer_copy(b1);
  ASSERT_NE(ti::gst::get_pose_meta(copy), nullptr);
  EXPECT_EQ(ti::gst::get_pose_meta(copy)->joint_positions_m, p1->joint_positions_m);
  EXPECT_EQ(p0->surface, nullptr);  // only with true-surface
  gst_buffer_unref(copy);
  gst_buffer_unref(b0);
  gst_buffer_unref(b1);
}

// true-surface: the pose meta also carries the posed mesh with its lit colours, around the
// joints of the same frame, the triangles shared between frames.
TEST(TiStudioSrc, TheTrueSurfaceWhenAskedFor) {
  Harness h("tistudiosrc cluster=2 output=rgbd true-surface=true");
  h.play();
  GstBuffer* b0 = h.pull();
  GstBuffer* b1 = gst_harness_pull(h.get());
  ASSERT_TRUE(b0 && b1);
  const ti::gst::PoseSample* p0 = ti::gst::get_pose_meta(b0);
  const ti::gst::PoseSample* p1 = ti::gst::get_pose_meta(b1);
  ASSERT_TRUE(p0 && p0->surface && p1 && p1->surface);
  const ti::gst::TrueSurfaceSample& s = *p0->surface;
  ASSERT_TRUE(s.triangles);
  EXPECT_GT(s.positions.size(), 10000u);
  EXPECT_EQ(s.rgb.size(), s.positions.size());
  EXPECT_GT(s.triangles->size(), s.positions.size());
  EXPECT_EQ(s.triangles, p1->surface->triangles);
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : s.positions)
    box.extend(v);
  for (const Eigen::Vector3d& j : p0->joint_positions_m)
    EXPECT_TRUE(box.contains(j.cast<float>()));
  float brightest = 0;
  for (const auto& c : s.rgb)
    brightest = std::max({brightest, c[0], c[1], c[2]});
  EXPECT_GT(brightest, 50);
  gst_buffer_unref(b0);
  gst_buffer_unref(b1);
}

TEST(TiStudioSrc, SizeFromCapsAndTheRigIsWrittenWhenAbsent) {
  const auto rig_path = temp_path("rig.yaml");
  std::filesystem::remove(rig_path);
  {
    Harness h("tistudiosrc rig=" + rig_path.string() +
              " ! capsfilter caps=video/x-ti-cluster,width=640,height=480,framerate=30/1");
    h.play();
    GstBuffer* b = h.pull();
    ASSERT_TRUE(b);
    EXPECT_EQ(gst_buffer_peek_memory(b, 0)->size, 640u * 480);
    EXPECT_EQ(GST_BUFFER_DURATION(b), GST_SECOND / 30);
    gst_buffer_unref(b);
  }
  ASSERT_TRUE(std::filesystem::exists(rig_path));
  EXPECT_EQ(ti::io::load_rig(rig_path), ti::studio::make_studio_rig({.width = 640, .height = 480}));
  // Read back: the file's size is used without any caps filter.
  {
    Harness h("tistudiosrc cluster=11 rig=" + rig_path.string());
    h.play();
    GstBuffer* b = h.pull();
    ASSERT_TRUE(b);
    g_autoptr(GstCaps) caps = gst_pad_get_current_caps(h->sinkpad);
    EXPECT_EQ(ti::gst::parse_cluster_caps(caps).width, 640);
    gst_buffer_unref(b);
  }
  // And a caps filter that disagrees with the file is a negotiation error that says why.
  const std::string e = pipeline_error("tistudiosrc rig=" + rig_path.string() +
                                       " ! video/x-ti-cluster,width=320 ! fakesink");
  EXPECT_NE(e.find("has 640x480 images"), std::string::npos) << e;
  std::filesystem::remove(rig_path);
}

TEST(TiStudioSrc, GroundTruthRgbdAndPlainColourOutputs) {
  {
    Harness h("tistudiosrc output=rgbd cluster=2");
    h.play();
    GstBuffer* b = h.pull();
    ASSERT_TRUE(b);
    g_autoptr(GstCaps) caps = gst_pad_get_current_caps(h->sinkpad);
    EXPECT_STREQ(gst_structure_get_name(gst_caps_get_structure(caps, 0)), "video/x-ti-rgbd");
    EXPECT_EQ(ti::gst::parse_cluster_caps(caps).cluster.id, 2);
    ASSERT_EQ(gst_buffer_n_memory(b), 2u);
    const auto depth = memory_bytes(b, 0);
    ASSERT_EQ(depth.size(), 2u * 320 * 240);
    EXPECT_EQ(gst_buffer_peek_memory(b, 1)->size, 3u * 320 * 240);
    int filled = 0;
    for (std::size_t i = 0; i < depth.size(); i += 2) {
      std::uint16_t mm;
      std::memcpy(&mm, &depth[i], 2);
      if (mm) {
        ++filled;
        EXPECT_GT(mm, 800);  // the performer is 1-3 m from a cluster
        EXPECT_LT(mm, 3500);
      }
    }
    EXPECT_GT(filled, 2000);
    EXPECT_NE(ti::gst::get_pose_meta(b), nullptr);
    gst_buffer_unref(b);
  }
  {
    Harness h("tistudiosrc output=colour");
    h.play();
    GstBuffer* b = h.pull();
    ASSERT_TRUE(b);
    g_autoptr(GstCaps) caps = gst_pad_get_current_caps(h->sinkpad);
    g_autoptr(GstCaps) want =
        gst_caps_from_string("video/x-raw,format=RGB,width=320,height=240,framerate=15/1");
    EXPECT_TRUE(gst_caps_is_subset(caps, want)) << gst_caps_to_string(caps);
    EXPECT_EQ(gst_buffer_get_size(b), 3u * 320 * 240);
    gst_buffer_unref(b);
  }
}

TEST(TiStudioSrc, SameSeedSameBytesAndEveryClusterRendersTheSamePose) {
  Harness a("tistudiosrc cluster=2 seed=5"), b("tistudiosrc cluster=2 seed=5"),
      c("tistudiosrc cluster=9 seed=5"), d("tistudiosrc cluster=2 seed=6");
  gst_harness_play(a.get());
  gst_harness_play(b.get());
  gst_harness_play(c.get());
  gst_harness_play(d.get());
  for (int i = 0; i < 3; ++i) {
    GstBuffer* ba = gst_harness_pull(a.get());
    GstBuffer* bb = gst_harness_pull(b.get());
    GstBuffer* bc = gst_harness_pull(c.get());
    GstBuffer* bd = gst_harness_pull(d.get());
    EXPECT_EQ(buffer_bytes(ba), buffer_bytes(bb)) << "frame " << i;
    EXPECT_NE(buffer_bytes(ba), buffer_bytes(bd)) << "frame " << i;  // other noise
    EXPECT_EQ(GST_BUFFER_PTS(ba), GST_BUFFER_PTS(bc));
    EXPECT_EQ(ti::gst::get_pose_meta(ba)->joint_positions_m,
              ti::gst::get_pose_meta(bc)->joint_positions_m);
    for (GstBuffer* x : {ba, bb, bc, bd})
      gst_buffer_unref(x);
  }
}

TEST(TiStudioSrc, SeekingRendersThePoseOfTheNewTime) {
  Harness h("tistudiosrc");
  h.play();
  GstBuffer* first = h.pull();
  gst_buffer_unref(first);
  ASSERT_TRUE(gst_harness_push_upstream_event(
      h.get(), gst_event_new_seek(1.0, GST_FORMAT_TIME, GST_SEEK_FLAG_FLUSH, GST_SEEK_TYPE_SET,
                                  2 * GST_SECOND, GST_SEEK_TYPE_NONE, 0)));
  GstBuffer* b = nullptr;
  // Skip what was queued before the flush.
  for (int i = 0; i < 10; ++i) {
    b = gst_harness_pull(h.get());
    if (GST_BUFFER_PTS(b) >= 2 * GST_SECOND)
      break;
    gst_buffer_unref(b);
    b = nullptr;
  }
  ASSERT_TRUE(b);
  EXPECT_EQ(GST_BUFFER_PTS(b), 2 * GST_SECOND);
  EXPECT_DOUBLE_EQ(ti::gst::get_pose_meta(b)->t_s, 2.0);
  gst_buffer_unref(b);
}

TEST(TiStudioSrc, BrokenInputIsAClearError) {
  const auto bad_rig = temp_path("bad-rig.yaml");
  std::ofstream(bad_rig) << "%YAML:1.0\n---\nrig_version: 1\nclusters:\n  - { id: 0 }\n";
  std::string e = pipeline_error("tistudiosrc rig=" + bad_rig.string() + " ! fakesink");
  EXPECT_NE(e.find("Cannot use the rig file"), std::string::npos) << e;
  EXPECT_NE(e.find(bad_rig.filename().string()), std::string::npos) << e;
  std::filesystem::remove(bad_rig);

  e = pipeline_error("tistudiosrc cluster=12 ! fakesink");
  EXPECT_NE(e.find("cluster 12 is not in the rig"), std::string::npos) << e;

  const auto bad_bvh = temp_path("bad.bvh");
  std::ofstream(bad_bvh) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
                            "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
                            "Xrotation\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\n"
                            "Frames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0\n";
  e = pipeline_error("tistudiosrc motion=" + bad_bvh.string() + " ! fakesink");
  EXPECT_NE(e.find("Cannot use the motion file"), std::string::npos) << e;
  EXPECT_NE(e.find(bad_bvh.filename().string()), std::string::npos) << e;
  std::filesystem::remove(bad_bvh);

  e = pipeline_error("tistudiosrc motion=/nonexistent/walk.bvh ! fakesink");
  EXPECT_NE(e.find("walk.bvh"), std::string::npos) << e;
}

TEST(TiStudioSrc, PlaysABvhFileAtTheStreamRateAndEndsWithIt) {
  // A small CMU-style file in centimetres (not one of the data files): the left arm rises from
  // 20 to 80 degrees over three frames 0.1 s apart.
  const auto bvh = temp_path("raise.bvh");
  {
    std::ofstream f(bvh);
    auto chain = [&](const char* a, const char* b, const char* c, double x, double y1, double y2,
                     double end_x, double end_y) {
      f << "JOINT " << a << "\n{\nOFFSET " << x << " " << y1 << " 0\nCHANNELS 3 Zrotation "
        << "Yrotation Xrotation\nJOINT " << b << "\n{\nOFFSET 0 " << y2 << " 0\nCHANNELS 3 "
        << "Zrotation Yrotation Xrotation\nJOINT " << c << "\n{\nOFFSET 0 " << y2 << " 0\n"
        << "CHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET " << end_x << " " << end_y
        << " 0\n}\n}\n}\n}\n";
    };
    f << "HIERARCHY\nROOT Hips\n{\nOFFSET 0 95 0\n"
         "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
    chain("LeftUpLeg", "LeftLeg", "LeftFoot", 9, -3, -43, 0, -8);
    chain("RightUpLeg", "RightLeg", "RightFoot", -9, -3, -43, 0, -8);
    f << "JOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT Neck\n{\nOFFSET 0 40 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT Head\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "End Site\n{\nOFFSET 0 20 0\n}\n}\n}\n";
    // Arms along +-x (a T-pose rest), children of the spine.
    f << "JOINT LeftArm\n{\nOFFSET 19 37 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT LeftForeArm\n{\nOFFSET 29 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT LeftHand\n{\nOFFSET 26 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "End Site\n{\nOFFSET 18 0 0\n}\n}\n}\n}\n"
         "JOINT RightArm\n{\nOFFSET -19 37 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT RightForeArm\n{\nOFFSET -29 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "JOINT RightHand\n{\nOFFSET -26 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n"
         "End Site\n{\nOFFSET -18 0 0\n}\n}\n}\n}\n}\n}\n";
    f << "MOTION\nFrames: 3\nFrame Time: 0.1\n";
    // Channels: root 6, legs 2 x 9, spine/neck/head 9, arms 2 x 9 = 51.
    for (double angle : {20.0, 50.0, 80.0}) {
      f << "0 95 0 0 0 0";
      for (int i = 0; i < 18 + 9; ++i)
        f << " 0";
      f << " " << -angle << " 0 0";  // LeftArm: negative Z rotation = below the horizontal
      for (int i = 0; i < 6 + 9; ++i)
        f << " 0";
      f << "\n";
    }
  }
  Harness h("tistudiosrc output=rgbd motion=" + bvh.string());
  gst_harness_play(h.get());
  gint64 duration = 0;
  ASSERT_TRUE(gst_element_query_duration(h->element, GST_FORMAT_TIME, &duration));
  EXPECT_EQ(duration, gint64(GST_SECOND / 5));  // two frame times of 0.1 s
  std::vector<double> hand_y, times;
  GstBuffer* b = nullptr;
  while (gst_harness_pull_until_eos(h.get(), &b) && b) {
    const ti::gst::PoseSample* p = ti::gst::get_pose_meta(b);
    ASSERT_NE(p, nullptr);
    hand_y.push_back(p->joint_positions_m[p->skeleton->find("hand_l")].y() -
                     p->joint_positions_m[p->skeleton->find("upper_arm_l")].y());
    times.push_back(p->t_s);
    gst_buffer_unref(b);
    b = nullptr;
  }
  // 0.2 s of motion at 15 frames/s: frames at 0, 1/15, 2/15 and 3/15 s, then EOS.
  ASSERT_EQ(times.size(), 4u);
  EXPECT_DOUBLE_EQ(times.back(), double(gst_util_uint64_scale(3, GST_SECOND, 15)) / GST_SECOND);
  // The wrist (0.55 m from the shoulder) follows the arm's angle below the horizontal: -20, -50,
  // -80 degrees at 0, 0.1, 0.2 s, interpolated in between.
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double angle = (20 + 60 * times[i] / 0.2) * 3.14159265358979 / 180;
    EXPECT_NEAR(hand_y[i], -0.55 * std::sin(angle), 0.02) << "t " << times[i];
  }
  std::filesystem::remove(bvh);
}

TEST(TiStudioSrc, LiveModeDeliversFramesOnTheClockWithOneFrameOfLatency) {
  Harness h("tistudiosrc is-live=true");
  gst_harness_use_testclock(h.get());
  gst_harness_play(h.get());
  for (guint64 n = 0; n < 3; ++n) {
    // Each frame waits for its time on the clock.
    ASSERT_TRUE(gst_harness_crank_single_clock_wait(h.get()));
    GstBuffer* b = gst_harness_pull(h.get());
    ASSERT_TRUE(b);
    EXPECT_EQ(GST_BUFFER_PTS(b), gst_util_uint64_scale(n, GST_SECOND, 15));
    gst_buffer_unref(b);
  }
  EXPECT_EQ(gst_harness_query_latency(h.get()), GST_SECOND / 15);
}

// Live sources on the pipeline's clock share the capture instants: frame n at n / rate of the
// running time in each, whatever the time each took to start (the base class's sync would shift
// every timestamp by the first frame's lateness, differently in each source).
TEST(TiStudioSrc, LiveSourcesStampFrameNAtNOverRateOfTheRunningTime) {
  ti::test::Pipeline p(
      "tistudiosrc cluster=0 output=rgbd is-live=true num-buffers=4 ! appsink name=a sync=false "
      "tistudiosrc cluster=5 output=rgbd is-live=true num-buffers=4 ! appsink name=b sync=false");
  ASSERT_TRUE(p);
  p.play();
  for (const char* sink : {"a", "b"})
    for (guint64 n = 0; n < 4; ++n) {
      GstSample* sample = p.pull_sample(sink, 30 * GST_SECOND);
      ASSERT_TRUE(sample) << sink << " frame " << n;
      EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(sample)),
                gst_util_uint64_scale(n, GST_SECOND, 15))
          << sink << " frame " << n;
      gst_sample_unref(sample);
    }
  EXPECT_EQ(p.error(), "");
}

// The test settings clock-skew and clock-offset: frame n at offset + n / rate x (1 + ppm / 10^6),
// frames before 0 not produced; live, the frames are captured at those times too.
TEST(TiStudioSrc, AClockSkewAndOffsetMoveTheFramesOffNOverRate) {
  ti::test::Pipeline p(
      "tistudiosrc output=rgbd num-buffers=3 clock-offset=-20000000 ! appsink name=a sync=false "
      "tistudiosrc output=rgbd num-buffers=3 clock-skew=1000 clock-offset=5000000 ! "
      "appsink name=b sync=false "
      "tistudiosrc output=rgbd is-live=true num-buffers=2 clock-skew=-1000 ! "
      "appsink name=c sync=false");
  ASSERT_TRUE(p);
  p.play();
  auto frame = [](guint64 n, double ppm, gint64 offset) {
    return GstClockTime(std::llround(
        double(gst_util_uint64_scale(n, GST_SECOND, 15)) * (1 + ppm / 1e6) + double(offset)));
  };
  const std::vector<std::pair<const char*, std::vector<GstClockTime>>> expected{
      {"a", {frame(1, 0, -20000000), frame(2, 0, -20000000), frame(3, 0, -20000000)}},
      {"b", {frame(0, 1000, 5000000), frame(1, 1000, 5000000), frame(2, 1000, 5000000)}},
      {"c", {frame(0, -1000, 0), frame(1, -1000, 0)}}};
  for (const auto& [sink, times] : expected)
    for (std::size_t i = 0; i < times.size(); ++i) {
      GstSample* sample = p.pull_sample(sink, 30 * GST_SECOND);
      ASSERT_TRUE(sample) << sink << " frame " << i;
      EXPECT_EQ(GST_BUFFER_PTS(gst_sample_get_buffer(sample)), times[i]) << sink << " " << i;
      gst_sample_unref(sample);
    }
  EXPECT_EQ(p.error(), "");
}

TEST(TiStudioSrc, ColourRowsFollowTheRawVideoStride) {
  // 322 x 3 = 966 bytes of pixels per row, padded to 968.
  Harness h("tistudiosrc output=colour ! capsfilter caps=video/x-raw,width=322,height=240");
  h.play();
  GstBuffer* b = h.pull();
  ASSERT_TRUE(b);
  EXPECT_EQ(gst_buffer_get_size(b), 968u * 240);
  gst_buffer_unref(b);
}

TEST(TiStudioSrc, IsLiveIsKnownBeforeTheFirstStateChange) {
  // A live source does not preroll: READY -> PAUSED must say NO_PREROLL, or a sink would wait.
  ti::test::Pipeline p("tistudiosrc is-live=true num-buffers=3 ! fakesink");
  ASSERT_TRUE(p);
  EXPECT_EQ(p.set_state(GST_STATE_PAUSED), GST_STATE_CHANGE_NO_PREROLL);
}

TEST(TiStudioSrc, ANewFrameRateMidStreamKeepsTimeGoingForwards) {
  Harness h("tistudiosrc ! capsfilter name=f caps=video/x-ti-cluster,framerate=10/1");
  h.play();
  GstBuffer* b = h.pull();
  GstClockTime last = GST_BUFFER_PTS(b);
  gst_buffer_unref(b);
  for (int i = 0; i < 10; ++i) {  // 1.0 s at 10 frames/s
    b = gst_harness_pull(h.get());
    EXPECT_GT(GST_BUFFER_PTS(b), last);
    last = GST_BUFFER_PTS(b);
    gst_buffer_unref(b);
  }
  GstElement* filter = gst_bin_get_by_name(GST_BIN(h->element), "f");
  ASSERT_TRUE(filter);
  gst_util_set_object_arg(G_OBJECT(filter), "caps", "video/x-ti-cluster,framerate=30/1");
  gst_object_unref(filter);
  int fast = 0;
  for (int i = 0; i < 20; ++i) {
    b = gst_harness_pull(h.get());
    ASSERT_TRUE(b);
    EXPECT_GT(GST_BUFFER_PTS(b), last) << "frame " << i << " after the change";
    if (GST_BUFFER_DURATION(b) == gst_util_uint64_scale(1, GST_SECOND, 30) ||
        GST_BUFFER_DURATION(b) == gst_util_uint64_scale(1, GST_SECOND, 30) + 1)
      ++fast;
    last = GST_BUFFER_PTS(b);
    gst_buffer_unref(b);
  }
  EXPECT_GT(fast, 10);  // the new rate took effect
}

TEST(TiStudioSrc, DurationOfABvhMotionAndNoReversePlayback) {
  Harness endless("tistudiosrc");
  endless.play();
  gst_buffer_unref(endless.pull());
  gint64 d = 0;
  ASSERT_TRUE(gst_element_query_duration(endless->element, GST_FORMAT_TIME, &d));
  EXPECT_EQ(d, -1);  // the procedural form never ends
  EXPECT_FALSE(gst_harness_push_upstream_event(
      endless.get(), gst_event_new_seek(-1.0, GST_FORMAT_TIME, GST_SEEK_FLAG_FLUSH,
                                        GST_SEEK_TYPE_SET, 0, GST_SEEK_TYPE_SET, GST_SECOND)));

  const auto bvh = temp_path("short.bvh");
  std::ofstream(bvh) << "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
                        "Zposition Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n"
                        "MOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0 0 0 0\n0 0 0 0 0 0\n";
  // One joint cannot drive a body: a clear error, not a duration.
  const std::string e = pipeline_error("tistudiosrc motion=" + bvh.string() + " ! fakesink");
  EXPECT_NE(e.find("Cannot use the motion file"), std::string::npos) << e;
  std::filesystem::remove(bvh);
}

TEST(TiStudioSrc, ASeekThatOnlySetsTheStopContinuesFromThePosition) {
  Harness h("tistudiosrc");
  gst_harness_play(h.get());
  GstClockTime last = 0;
  for (int i = 0; i < 10; ++i) {
    GstBuffer* b = gst_harness_pull(h.get());
    last = GST_BUFFER_PTS(b);
    gst_buffer_unref(b);
  }
  ASSERT_TRUE(gst_harness_push_upstream_event(
      h.get(), gst_event_new_seek(1.0, GST_FORMAT_TIME, GST_SEEK_FLAG_FLUSH, GST_SEEK_TYPE_NONE, 0,
                                  GST_SEEK_TYPE_SET, 100 * GST_SECOND)));
  // Whatever was queued before the flush, nothing goes back to the start.
  for (int i = 0; i < 5; ++i) {
    GstBuffer* b = gst_harness_pull(h.get());
    ASSERT_TRUE(b);
    EXPECT_GE(GST_BUFFER_PTS(b) + GST_SECOND / 15 * 3, last) << "frame " << i << " after the seek";
    gst_buffer_unref(b);
  }
}

TEST(TiStudioSrc, EmptyFramesShowTheRoomThenThePerformanceStarts) {
  // Ground truth: no depth and the noise-free room while empty; the performer afterwards, at the
  // pose of t = 0 (the performance starts after the empty frames).
  Harness rgbd("tistudiosrc output=rgbd empty-frames=2");
  Harness plain("tistudiosrc output=rgbd");
  rgbd.play();
  GstBuffer* e0 = rgbd.pull();
  GstBuffer* e1 = gst_harness_pull(rgbd.get());
  GstBuffer* p0 = gst_harness_pull(rgbd.get());
  plain.play();
  GstBuffer* reference = plain.pull();
  ASSERT_TRUE(e0 && e1 && p0 && reference);
  for (GstBuffer* e : {e0, e1}) {
    const std::vector<std::uint8_t> depth = memory_bytes(e, 0);
    EXPECT_TRUE(std::all_of(depth.begin(), depth.end(), [](std::uint8_t v) { return v == 0; }));
    const std::vector<std::uint8_t> colour = memory_bytes(e, 1);
    EXPECT_GT(std::count_if(colour.begin(), colour.end(), [](std::uint8_t v) { return v > 20; }),
              std::ptrdiff_t(colour.size() / 2));  // the lit room
    EXPECT_EQ(ti::gst::get_pose_meta(e), nullptr);
  }
  EXPECT_EQ(GST_BUFFER_PTS(p0), 2 * GST_SECOND / 15);
  const ti::gst::PoseSample* pose = ti::gst::get_pose_meta(p0);
  ASSERT_NE(pose, nullptr);
  EXPECT_DOUBLE_EQ(pose->t_s, 0.0);
  // The same pose, so the same true depth, as a stream without empty frames shows first.
  EXPECT_EQ(memory_bytes(p0, 0), memory_bytes(reference, 0));
  for (GstBuffer* b : {e0, e1, p0, reference})
    gst_buffer_unref(b);
}
