// titrinocular and tirgbdview in pipelines: the studio through depth against the studio's own
// ground truth, the background plate, property changes, and malformed input.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "common/middlebury.h"
#include "core/rig.h"
#include "gst/caps.h"
#include "gst/media_types.h"
#include "gst/pose_meta.h"
#include "io/rig_file.h"
#include "stereo/depth_accuracy.h"
#include "studio/studio_rig.h"

namespace {

using ti::test::Harness;
using ti::test::memory_bytes;
using ti::test::Pipeline;
using ti::test::pipeline_error;

cv::Mat depth_of(GstBuffer* b, int w, int h) {
  const std::vector<std::uint8_t> bytes = memory_bytes(b, 0);
  EXPECT_EQ(bytes.size(), std::size_t(2 * w * h));
  cv::Mat m(h, w, CV_16UC1);
  std::memcpy(m.data, bytes.data(), std::min(bytes.size(), std::size_t(2 * w * h)));
  return m;
}

}  // namespace

// The studio's cluster 1 seen through titrinocular, against the studio's true depth of the same
// frames: the accuracy targets, the learning frames, caps and metadata.
TEST(TiTrinocular, StudioThroughDepthMeetsTheAccuracyTargets) {
  constexpr int kEmpty = 10, kFrames = 18;
  const std::string src = "tistudiosrc cluster=1 empty-frames=" + std::to_string(kEmpty) +
                          " num-buffers=" + std::to_string(kFrames);
  Pipeline p(src + " ! titrinocular name=depth ! appsink name=measured sync=false " + src +
             " output=rgbd ! appsink name=truth sync=false");
  ASSERT_TRUE(p);
  ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
  ti::stereo::DepthAccuracyPool pool;
  int learning_outputs_with_depth = 0;
  for (int i = 0; i < kFrames; ++i) {
    GstSample* a = p.pull_sample("measured");
    GstSample* b = p.pull_sample("truth");
    ASSERT_TRUE(a && b) << "frame " << i;
    GstBuffer* ba = gst_sample_get_buffer(a);
    GstBuffer* bb = gst_sample_get_buffer(b);
    EXPECT_EQ(GST_BUFFER_PTS(ba), GST_BUFFER_PTS(bb));
    const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(gst_sample_get_caps(a));
    if (i == 0) {
      // The output keeps the calibration: it is the studio's cluster 1.
      const GstStructure* s = gst_caps_get_structure(gst_sample_get_caps(a), 0);
      EXPECT_STREQ(gst_structure_get_name(s), ti::gst::kRgbdMediaType);
      EXPECT_EQ(info.cluster, ti::studio::make_studio_rig().clusters[1]) << "calibration";
      EXPECT_EQ(gst_buffer_n_memory(ba), 2u);
    }
    const cv::Mat d = depth_of(ba, info.width, info.height);
    if (i < kEmpty) {
      learning_outputs_with_depth += cv::countNonZero(d) > 0;
      EXPECT_EQ(ti::gst::get_pose_meta(ba), nullptr);  // nobody there
    } else {
      // The true pose of the studio goes through.
      EXPECT_NE(ti::gst::get_pose_meta(ba), nullptr);
      pool.add(d, depth_of(bb, info.width, info.height));
    }
    gst_sample_unref(a);
    gst_sample_unref(b);
  }
  EXPECT_EQ(learning_outputs_with_depth, 0);
  const ti::stereo::DepthAccuracy acc = pool.result();
  std::printf("titrinocular, studio cluster 1, %d frames: %s\n", kFrames - kEmpty,
              acc.summary().c_str());
  EXPECT_GE(acc.coverage, 0.85);
  EXPECT_LE(acc.median_rel_error, 0.02);
  EXPECT_LE(acc.wrong_10_percent, 0.02);

  // The element said when the plate was learnt, and counts its frames.
  const ti::test::Structure ms = p.bus().element_message(5 * GST_SECOND);
  ASSERT_TRUE(ms);
  EXPECT_TRUE(gst_structure_has_name(ms.get(), "ti-background-learnt"));
  guint64 frames = 0;
  EXPECT_TRUE(gst_structure_get_uint64(ms.get(), "frames", &frames));
  EXPECT_EQ(frames, guint64(kEmpty));
  GstElement* depth = p.element("depth");
  GstStructure* stats = nullptr;
  g_object_get(depth, "stats", &stats, nullptr);
  ASSERT_TRUE(stats);
  guint64 n = 0, learning = 0;
  double mean_ms = 0;
  EXPECT_TRUE(gst_structure_get_uint64(stats, "frames", &n));
  EXPECT_TRUE(gst_structure_get_uint64(stats, "learning-frames", &learning));
  EXPECT_TRUE(gst_structure_get_double(stats, "mean-ms", &mean_ms));
  EXPECT_EQ(n, guint64(kFrames));
  EXPECT_EQ(learning, guint64(kEmpty));
  EXPECT_GT(mean_ms, 0);
  gst_structure_free(stats);
}

// take-plate while running: the next learn-frames frames become the plate again (no depth), and
// with the performer in view the learnt "background" hides most of them right afterwards.
TEST(TiTrinocular, TakePlateRelearnsTheBackground) {
  Pipeline p(
      "tistudiosrc cluster=0 empty-frames=3 num-buffers=14 ! titrinocular name=depth "
      "learn-frames=3 background-mode=plate ! appsink name=out sync=false");
  ASSERT_TRUE(p);
  GstElement* depth = p.element("depth");
  ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
  std::vector<int> with_depth;
  for (int i = 0; i < 14; ++i) {
    GstSample* s = p.pull_sample("out");
    ASSERT_TRUE(s);
    with_depth.push_back(cv::countNonZero(depth_of(gst_sample_get_buffer(s), 320, 240)));
    gst_sample_unref(s);
    if (i == 5)  // frames 6-8 (the performer) become the new plate
      g_signal_emit_by_name(depth, "take-plate");
  }
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(with_depth[i], 0) << "frame " << i;
  for (int i = 3; i <= 5; ++i)
    EXPECT_GT(with_depth[i], 3000) << "frame " << i;
  // Buffers already in flight when the property changed may still be matched; at most one.
  int relearnt = 0;
  for (int i = 6; i <= 9; ++i)
    relearnt += with_depth[i] == 0;
  EXPECT_GE(relearnt, 3);
  // Right after the new plate the performer has hardly moved (a fifth of a second): most of
  // them is now part of the background.
  EXPECT_LT(with_depth[9], with_depth[5] / 2);
}

TEST(TiTrinocular, MalformedBuffersAreStreamErrorsNamingTheProblem) {
  const ti::core::Cluster cluster =
      ti::studio::make_studio_rig({.width = 64, .height = 48}).clusters[0];
  g_autoptr(GstCaps) caps = ti::gst::make_cluster_caps(ti::gst::kClusterMediaType,
                                                       {64, 48, {15, 1}, cluster, std::nullopt});
  {
    Harness h("titrinocular");
    h.set_src_caps(gst_caps_ref(caps));
    // Three memories instead of four.
    GstBuffer* b = gst_buffer_new();
    for (int i = 0; i < 3; ++i)
      gst_buffer_append_memory(b, gst_allocator_alloc(nullptr, 64 * 48, nullptr));
    EXPECT_EQ(h.push(b), GST_FLOW_ERROR);
  }

  // A short colour memory, via a pipeline to read the message.
  Pipeline p("appsrc name=src ! titrinocular ! fakesink");
  ASSERT_TRUE(p);
  g_object_set(p.element("src"), "caps", caps, "format", GST_FORMAT_TIME, nullptr);
  p.play();
  GstBuffer* bad = gst_buffer_new();
  for (int i = 0; i < 3; ++i)
    gst_buffer_append_memory(bad, gst_allocator_alloc(nullptr, 64 * 48, nullptr));
  gst_buffer_append_memory(bad, gst_allocator_alloc(nullptr, 64 * 48, nullptr));  // not x3
  GST_BUFFER_PTS(bad) = 0;
  p.push("src", bad);
  const std::string text = p.error(10 * GST_SECOND);
  ASSERT_FALSE(text.empty());
  EXPECT_NE(text.find("memory 3"), std::string::npos) << text;
  EXPECT_NE(text.find("RGB"), std::string::npos) << text;
}

TEST(TiTrinocular, UnusableCalibrationOrDepthRangeIsAnError) {
  // A depth range the baseline cannot search.
  std::string text = pipeline_error(
      "tistudiosrc num-buffers=1 ! titrinocular min-depth=0.05 max-depth=100 ! fakesink");
  EXPECT_NE(text.find("hypotheses"), std::string::npos) << text;
  text =
      pipeline_error("tistudiosrc num-buffers=1 ! titrinocular min-depth=3 max-depth=2 ! fakesink");
  EXPECT_NE(text.find("min-depth"), std::string::npos) << text;
}

namespace {

GstMemory* memory_of(const std::vector<std::uint8_t>& bytes) {
  void* data = g_memdup2(bytes.data(), bytes.size());
  return gst_memory_new_wrapped(GstMemoryFlags(0), data, bytes.size(), 0, bytes.size(), data,
                                g_free);
}

// A cluster buffer of `w` x `h` tight memories: three GRAY8 images of a textured plane 10 px of
// disparity away (Tsukuba's geometry: 6 m) and an RGB image.
GstBuffer* plane_buffer(int w, int h, int frame) {
  std::vector<std::uint8_t> wide(std::size_t(w + 40) * h);
  for (std::size_t i = 0; i < wide.size(); ++i)
    wide[i] = std::uint8_t((i * 2654435761u + std::size_t(frame) * 97) >> 13);
  GstBuffer* b = gst_buffer_new();
  for (int j = 0; j < 3; ++j) {
    const int x0 = j == 0 ? 20 : (j == 1 ? 30 : 10);
    std::vector<std::uint8_t> img(std::size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        img[std::size_t(y) * w + x] = wide[std::size_t(y) * (w + 40) + x0 + x];
    gst_buffer_append_memory(b, memory_of(img));
  }
  const std::vector<std::uint8_t> colour(std::size_t(3) * w * h, 0x80);
  gst_buffer_append_memory(b, memory_of(colour));
  GST_BUFFER_PTS(b) = GstClockTime(frame) * GST_SECOND / 15;
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

GstCaps* tsukuba_caps(int w, int h, const ti::core::Cluster& cluster) {
  return ti::gst::make_cluster_caps(ti::gst::kClusterMediaType,
                                    {w, h, {15, 1}, cluster, std::nullopt});
}

ti::core::Cluster tsukuba_cluster_of_size(int w, int h) {
  ti::core::Cluster cl;
  cl.camera(ti::core::CameraRole::kReference) = ti::test::tsukuba_camera(3, w, h);
  cl.camera(ti::core::CameraRole::kSecond) = ti::test::tsukuba_camera(4, w, h);
  cl.camera(ti::core::CameraRole::kThird) = ti::test::tsukuba_camera(2, w, h);
  cl.camera(ti::core::CameraRole::kColour) = ti::test::tsukuba_camera(3, w, h);
  return cl;
}

}  // namespace

// The caps allow any size from 1x1, and the size may change mid-stream: every output has the
// size of the caps in force, and depth comes back for the plane once the size allows it.
TEST(TiTrinocular, TinyFramesAndANewSizeMidStream) {
  Harness h("titrinocular");
  g_object_set(h.element(), "background-mode", 2 /* none */, "min-depth", 3.0, "max-depth", 20.0,
               nullptr);
  for (auto [w, hh] : {std::pair{1, 1}, std::pair{8, 6}, std::pair{3, 2}, std::pair{64, 48}}) {
    h.set_src_caps(tsukuba_caps(w, hh, tsukuba_cluster_of_size(w, hh)));
    for (int frame = 0; frame < 2; ++frame) {
      ASSERT_EQ(h.push(plane_buffer(w, hh, frame)), GST_FLOW_OK) << w << "x" << hh;
      GstBuffer* out = h.pull();
      ASSERT_TRUE(out);
      ASSERT_EQ(gst_buffer_n_memory(out), 2u);
      const cv::Mat d = depth_of(out, w, hh);
      EXPECT_EQ(memory_bytes(out, 1).size(), std::size_t(3 * w * hh));
      g_autoptr(GstCaps) caps = h.output_caps();
      const ti::gst::ClusterStreamInfo info = ti::gst::parse_cluster_caps(caps);
      EXPECT_EQ(info.width, w);
      EXPECT_EQ(info.height, hh);
      int right = 0;
      for (int y = 0; y < hh; ++y)
        for (int x = 0; x < w; ++x)
          right += std::abs(d.at<std::uint16_t>(y, x) - 6000) < 60;
      if (w < 5 || hh < 5) {
        EXPECT_EQ(cv::countNonZero(d), 0) << w << "x" << hh;
      } else if (w >= 64) {
        EXPECT_GT(right, w * hh / 2) << w << "x" << hh;
      }
      gst_buffer_unref(out);
    }
  }
  // A buffer of the old size after the new caps is an error, not a read past its end.
  h.set_src_caps(tsukuba_caps(80, 60, tsukuba_cluster_of_size(80, 60)));
  EXPECT_EQ(h.push(plane_buffer(64, 48, 0)), GST_FLOW_ERROR);
}

// A calibration the caps parser accepts but that cannot be rectified (the third camera at the
// reference camera's centre) refuses the caps with an error that says why.
TEST(TiTrinocular, CapsThatCannotBeRectifiedAreRefused) {
  Harness h("titrinocular");
  ti::core::Cluster cl = tsukuba_cluster_of_size(16, 12);
  cl.id = 3;
  cl.camera(ti::core::CameraRole::kThird).extrinsics.translation_m = Eigen::Vector3d::Zero();
  h.set_src_caps(tsukuba_caps(16, 12, cl));
  EXPECT_EQ(h.push(plane_buffer(16, 12, 0)), GST_FLOW_NOT_NEGOTIATED);
  const std::string text = h.error();
  EXPECT_NE(text.find("cluster 3"), std::string::npos) << text;
  EXPECT_NE(text.find("centre"), std::string::npos) << text;
  // Usable caps afterwards work.
  h.set_src_caps(tsukuba_caps(16, 12, tsukuba_cluster_of_size(16, 12)));
  EXPECT_EQ(h.push(plane_buffer(16, 12, 0)), GST_FLOW_OK);
}

// Background properties changed and the stats read from another thread while frames stream.
// take-plate during learning starts the count of plate frames again.
TEST(TiTrinocular, PropertiesChangeWhileStreaming) {
  constexpr int kW = 24, kH = 18, kFrames = 40;
  Harness h("titrinocular");
  GstElement* e = h.element();
  g_object_set(e, "learn-frames", 4, "min-depth", 3.0, "max-depth", 20.0, nullptr);
  h.set_src_caps(tsukuba_caps(kW, kH, tsukuba_cluster_of_size(kW, kH)));
  for (int frame = 0; frame < 2; ++frame) {
    ASSERT_EQ(h.push(plane_buffer(kW, kH, 0)), GST_FLOW_OK);
    gst_buffer_unref(h.pull());
  }
  g_signal_emit_by_name(e, "take-plate");
  for (int frame = 0; frame < 5; ++frame) {
    ASSERT_EQ(h.push(plane_buffer(kW, kH, 0)), GST_FLOW_OK);
    gst_buffer_unref(h.pull());
  }
  const ti::test::Structure m = h.bus().element_message();
  ASSERT_TRUE(m);
  guint64 learnt = 0;
  EXPECT_TRUE(gst_structure_get_uint64(m.get(), "frames", &learnt));
  EXPECT_EQ(learnt, 4u);  // the plate requested, not the frames before the request

  std::atomic<bool> done{false};
  std::thread changer([&] {
    for (int i = 0; !done; ++i) {
      g_object_set(e, "background-mode", i % 3, "threshold", 2.0 + i % 5, "learn-frames", 1 + i % 3,
                   "learning-rate", 0.01 * (i % 7), nullptr);
      if (i % 4 == 0)
        g_signal_emit_by_name(e, "take-plate");
      GstStructure* stats = nullptr;
      g_object_get(e, "stats", &stats, nullptr);
      gst_structure_free(stats);
      g_usleep(100);
    }
  });
  for (int frame = 0; frame < kFrames; ++frame) {
    ASSERT_EQ(h.push(plane_buffer(kW, kH, frame)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    ASSERT_TRUE(out);
    EXPECT_EQ(memory_bytes(out, 0).size(), std::size_t(2 * kW * kH));
    gst_buffer_unref(out);
  }
  done = true;
  changer.join();
  EXPECT_EQ(h.stat("frames"), guint64(2 + 5 + kFrames));
  EXPECT_EQ(h.error(), "");
}

// Real images through the capture path: Middlebury's Tsukuba views as four image files into
// ticlustermux with a rig file describing that collinear rig, then titrinocular.
TEST(TiTrinocular, TsukubaThroughClusterMux) {
  TI_REQUIRE_SHARED_DATA(ti::test::tsukuba_dir());
  const cv::Mat truth = ti::test::read_gray(ti::test::tsukuba_dir() / "truedisp.row3.col3.pgm");
  ASSERT_FALSE(truth.empty());
  for (auto [second, third] : {std::pair{4, 2}, std::pair{5, 1}}) {
    const std::filesystem::path rig_path = ti::test::temp_path("tsukuba-rig.yaml");
    ti::io::save_rig({{ti::test::tsukuba_cluster(second, third, 7)}, std::nullopt}, rig_path);
    auto view = [](int column, const char* format, const char* pad) {
      return "filesrc location=" + ti::test::tsukuba_view(column).string() +
             " ! pnmdec ! videoconvert ! video/x-raw,format=" + format +
             " ! imagefreeze num-buffers=1 ! m." + pad + " ";
    };
    Pipeline p("ticlustermux name=m cluster=7 rig=" + rig_path.string() +
               " ! titrinocular background-mode=none min-depth=3 max-depth=20 fill-holes=true "
               "! appsink name=out sync=false " +
               view(3, "GRAY8", "sink_ref") + view(second, "GRAY8", "sink_second") +
               view(third, "GRAY8", "sink_third") + view(3, "RGB", "sink_colour"));
    ASSERT_TRUE(p);
    ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
    GstSample* sample = p.pull_sample("out");
    ASSERT_TRUE(sample);
    const ti::gst::ClusterStreamInfo info =
        ti::gst::parse_cluster_caps(gst_sample_get_caps(sample));
    EXPECT_EQ(info.cluster, ti::test::tsukuba_cluster(second, third, 7));
    const cv::Mat depth = depth_of(gst_sample_get_buffer(sample), 384, 288);
    const ti::test::DisparityScore score = ti::test::score_tsukuba(depth, truth);
    std::printf(
        "Tsukuba through ticlustermux ! titrinocular, col3 + col%d/col%d: %.2f %% of %d "
        "known pixels off by more than 1 px\n",
        second, third, 100 * score.bad_rate(), score.known);
    EXPECT_LE(score.bad_rate(), 0.05);
    gst_sample_unref(sample);
    std::filesystem::remove(rig_path);
  }
}

TEST(TiRgbdView, DrawsDepthAndColourSideBySide) {
  Harness h(
      "tistudiosrc output=rgbd cluster=2 ! tirgbdview near=1 far=3.5 ! "
      "capsfilter caps=video/x-raw,format=RGB");
  h.play();
  GstBuffer* b = h.pull();
  ASSERT_TRUE(b);
  g_autoptr(GstCaps) caps = h.output_caps();
  GstVideoInfo info;
  ASSERT_TRUE(gst_video_info_from_caps(&info, caps));
  EXPECT_EQ(GST_VIDEO_INFO_WIDTH(&info), 640);
  EXPECT_EQ(GST_VIDEO_INFO_HEIGHT(&info), 240);
  const std::vector<std::uint8_t> px = ti::test::buffer_bytes(b);
  const int stride = GST_VIDEO_INFO_PLANE_STRIDE(&info, 0);
  // The top-left corner is room (no depth): black on the left, the room's colour on the right.
  EXPECT_EQ(px[0] + px[1] + px[2], 0);
  EXPECT_GT(px[320 * 3] + px[320 * 3 + 1] + px[320 * 3 + 2], 0);
  // The performer's middle has depth: coloured on the left.
  const int y = 120;
  int coloured = 0;
  for (int x = 100; x < 220; ++x)
    coloured +=
        px[y * stride + 3 * x] + px[y * stride + 3 * x + 1] + px[y * stride + 3 * x + 2] > 0;
  EXPECT_GT(coloured, 10);
  gst_buffer_unref(b);
}
