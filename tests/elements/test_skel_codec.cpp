// tiskelenc / tiskeldec: key and delta frames, force-key-unit both ways, statistics, the decoded
// skeleton, and a decoder fed frames that are missing, corrupt or out of order.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/body_frame.h"
#include "common/cylinder_body.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "common/tracking_sources.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/skeleton_meta.h"
#include "studio/calibration_pose.h"
#include "studio/surface_samples.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

using ti::test::body_frame;

using ti::test::Harness;

// tiskelenc with `properties` ("name=value name=value"), fed clouds at 15 frames/s.
struct Encoder : Harness {
  explicit Encoder(const std::string& properties) : Harness("tiskelenc", properties) {
    set_src_caps("application/x-ti-cloud, framerate=(fraction)15/1");
  }
};

// tiskeldec with `properties`, fed frames at 15 frames/s.
struct Decoder : Harness {
  explicit Decoder(const std::string& properties = "") : Harness("tiskeldec", properties) {
    set_src_caps("application/x-ti-skel, framerate=(fraction)15/1");
  }
};

bool is_key(GstBuffer* b) {
  return !GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_DELTA_UNIT);
}

// Encodes `n` frames of the body; returns each frame's bytes.
std::vector<Bytes> encode(int n, const std::string& properties, std::vector<bool>* keys = nullptr) {
  const ti::test::CylinderBody body;
  Encoder h(properties);
  std::vector<Bytes> frames;
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    if (keys)
      keys->push_back(is_key(out));
    frames.push_back(ti::test::buffer_bytes(out));
    gst_buffer_unref(out);
  }
  return frames;
}

GstBuffer* frame_buffer(const Bytes& f, int k) {
  GstBuffer* b = gst_buffer_new_memdup(f.data(), f.size());
  GST_BUFFER_PTS(b) = guint64(k) * GST_SECOND / 15;
  return b;
}

// The frame number of a buffer from its timestamp.
int frame_of(GstBuffer* b) {
  return int(std::lround(double(GST_BUFFER_PTS(b)) * 15 / GST_SECOND));
}

// Upstream force-key-unit events that reached the harness's source.
int key_requests(Harness& h) {
  int n = 0;
  while (GstEvent* e = gst_harness_try_pull_upstream_event(h.get())) {
    if (gst_video_event_is_force_key_unit(e))
      ++n;
    gst_event_unref(e);
  }
  return n;
}

TEST(SkelEnc, KeyFramesFirstAndEveryInterval) {
  std::vector<bool> keys;
  const std::vector<Bytes> frames = encode(12, "key-frame-interval=5 residual-level=25", &keys);
  ASSERT_EQ(keys.size(), 12u);
  for (int k = 0; k < 12; ++k)
    EXPECT_EQ(keys[std::size_t(k)], k % 5 == 0) << k;
  // A delta frame is much smaller than a key frame.
  EXPECT_LT(frames[1].size() * 2, frames[0].size());
}

TEST(SkelEnc, PostsFigures) {
  const ti::test::CylinderBody body;
  Encoder h("residual-level=50");
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    gst_buffer_unref(h.pull());
  }
  int messages = 0;
  for (const ti::test::Structure& m : h.element_messages("ti-skelenc")) {
    const GstStructure* s = m.get();
    guint64 bytes = 0, points = 0;
    double ratio = 0, bpp = 0;
    gboolean key = FALSE;
    EXPECT_TRUE(gst_structure_get_uint64(s, "bytes", &bytes));
    EXPECT_TRUE(gst_structure_get_uint64(s, "input-points", &points));
    EXPECT_TRUE(gst_structure_get_double(s, "ratio", &ratio));
    EXPECT_TRUE(gst_structure_get_double(s, "bits-per-point", &bpp));
    EXPECT_TRUE(gst_structure_get_boolean(s, "key", &key));
    EXPECT_EQ(bool(key), messages == 0);
    // Key frames say what the encoder measured of its input and model.
    double noise = -1;
    guint64 cells = 0;
    EXPECT_EQ(bool(gst_structure_get_double(s, "model-noise-mm", &noise)), bool(key));
    EXPECT_EQ(bool(gst_structure_get_uint64(s, "model-cells", &cells)), bool(key));
    if (key) {
      EXPECT_GE(noise, 0);
      EXPECT_LT(noise, 2) << "the cylinder body is clean";
      EXPECT_GT(cells, 100u);
    }
    EXPECT_NEAR(ratio, 15.0 * double(points) / double(bytes), 1e-9);
    EXPECT_NEAR(bpp, 8.0 * double(bytes) / double(points), 1e-9);
    ++messages;
  }
  EXPECT_EQ(messages, 3);
  EXPECT_EQ(h.stat("frames"), 3u);
  EXPECT_EQ(h.stat("key-frames"), 1u);
}

// bitrate=: every sliding second of the stream (15 frames, sizes read from the buffers) within
// 10 % of the target, key frames included, and a new target held from a second after it is set
// (on the studio's frames the first second too: docs/benchmarks.md).
TEST(SkelEnc, HoldsTheBitrate) {
  const ti::test::CylinderBody body;
  Encoder h("bitrate=120 key-frame-interval=30");
  std::vector<double> sizes;
  for (int k = 0; k < 90; ++k) {
    if (k == 45)
      g_object_set(h.element(), "bitrate", 240u, nullptr);
    ASSERT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    sizes.push_back(double(gst_buffer_get_size(out)));
    gst_buffer_unref(out);
  }
  auto worst = [&](int from, int to, double kbps) {
    double w = 0;
    for (int a = from; a + 15 <= to; ++a) {
      double sum = 0;
      for (int k = a; k < a + 15; ++k)
        sum += sizes[std::size_t(k)];
      w = std::max(w, std::abs(sum * 8 / 1000 / kbps - 1));
    }
    return w;
  };
  // From the second second on: the first frames find how this small body's sizes follow the
  // settings (mostly the images' headers).
  EXPECT_LT(worst(15, 45, 120), 0.1);
  EXPECT_LT(worst(45 + 15, 90, 240), 0.1);
  // The messages say what was chosen and what came of it.
  int messages = 0;
  for (const ti::test::Structure& m : h.element_messages("ti-skelenc")) {
    const GstStructure* st = m.get();
    double target = 0, rate = 0, budget = 0;
    int rung = -1;
    EXPECT_TRUE(gst_structure_get_double(st, "target-kbps", &target));
    EXPECT_TRUE(gst_structure_get_double(st, "rate-kbps", &rate));
    EXPECT_TRUE(gst_structure_get_double(st, "budget-bytes", &budget));
    EXPECT_TRUE(gst_structure_get_int(st, "rung", &rung));
    EXPECT_EQ(target, messages < 45 ? 120 : 240) << messages;
    gboolean key = FALSE;
    gst_structure_get_boolean(st, "key", &key);
    int level = -1;
    EXPECT_EQ(bool(gst_structure_get_int(st, "residual-level", &level)), !key);
    ++messages;
  }
  EXPECT_EQ(messages, 90);
  EXPECT_NEAR(ti::test::stat_double(h.element(), "bitrate-kbps"), 180, 20);
}

// A bitrate no key frame can fit: a warning that says so, once, and the frames still go out.
TEST(SkelEnc, WarnsWhenTheBitrateIsTooLow) {
  const ti::test::CylinderBody body;
  Encoder h("bitrate=5 key-frame-interval=2");
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    gst_buffer_unref(h.pull());
  }
  int warnings = 0;
  for (const std::string& w : h.warnings()) {
    EXPECT_NE(w.find("bitrate 5 kbit/s is too low"), std::string::npos) << w;
    ++warnings;
  }
  EXPECT_EQ(warnings, 1);
}

TEST(SkelEnc, HonoursForceKeyUnitFromBothSides) {
  const ti::test::CylinderBody body;
  Encoder h("key-frame-interval=0");
  std::vector<bool> keys;
  auto frame = [&](int k) {
    ASSERT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    keys.push_back(is_key(out));
    gst_buffer_unref(out);
  };
  frame(0);
  frame(1);
  // From downstream (a depayloader that lost packets).
  EXPECT_TRUE(gst_harness_push_upstream_event(
      h.get(), gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 1)));
  frame(2);
  frame(3);
  // From upstream.
  EXPECT_TRUE(h.push_event(gst_video_event_new_downstream_force_key_unit(
      GST_CLOCK_TIME_NONE, GST_CLOCK_TIME_NONE, GST_CLOCK_TIME_NONE, FALSE, 2)));
  frame(4);
  frame(5);
  EXPECT_EQ(keys, (std::vector<bool>{true, false, true, false, true, false}));
  // Each requested key frame was announced downstream.
  int announced = 0;
  while (GstEvent* e = gst_harness_try_pull_event(h.get())) {
    if (gst_video_event_is_force_key_unit(e))
      ++announced;
    gst_event_unref(e);
  }
  EXPECT_EQ(announced, 2);
}

// Without files or pose meta: frames are dropped, with a message saying why, until the performer
// stands in a calibration pose; then the first frame out is a key frame numbered as the input's.
TEST(SkelEnc, WithoutSkeletonWaitsForTheCalibrationPose) {
  Encoder h("");
  const ti::test::CylinderBody body;  // a few cylinders: no person
  for (int k = 0; k < 2; ++k) {
    GstBuffer* in = ti::gst::cloud_to_buffer(body.rest());
    GST_BUFFER_PTS(in) = GstClockTime(k) * GST_SECOND;  // a message a second
    EXPECT_EQ(h.push(in), GST_FLOW_OK);
  }
  EXPECT_EQ(h.try_pull(), nullptr);
  int waiting = 0;
  for (const ti::test::Structure& st : h.element_messages("ti-skelenc-waiting")) {
    ++waiting;
    EXPECT_NE(
        std::string(gst_structure_get_string(st.get(), "reason")).find("waiting for the performer"),
        std::string::npos);
  }
  EXPECT_EQ(waiting, 2);
  // The studio's performer in its T-pose.
  ti::studio::StudioSettings settings;
  settings.start_pose = ti::studio::CalibrationPose::kT;
  const auto performer = ti::test::make_performer(settings);
  GstBuffer* in = ti::gst::cloud_to_buffer(
      ti::studio::sample_surface(performer->body(), performer->pose(0.5), 40000, 1));
  GST_BUFFER_PTS(in) = 2 * GST_SECOND;
  ASSERT_EQ(h.push(in), GST_FLOW_OK);
  GstBuffer* out = h.pull();
  ASSERT_NE(out, nullptr);
  EXPECT_FALSE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DELTA_UNIT));
  EXPECT_EQ(GST_BUFFER_OFFSET(out), 2u);  // frames 0 and 1 were dropped
  gst_buffer_unref(out);
  EXPECT_TRUE(h.error().empty());
}

// start=calibration-pose with only a T-pose accepted: an A-pose is refused, and it says so.
TEST(SkelEnc, CalibrationPoseOnlyTheOneAskedFor) {
  Encoder h("start=calibration-pose calibration-pose=t-pose");
  ti::studio::StudioSettings settings;
  settings.start_pose = ti::studio::CalibrationPose::kA;
  const auto performer = ti::test::make_performer(settings);
  EXPECT_EQ(h.push(ti::gst::cloud_to_buffer(
                ti::studio::sample_surface(performer->body(), performer->pose(0.5), 40000, 1))),
            GST_FLOW_OK);
  EXPECT_EQ(h.try_pull(), nullptr);
  bool said = false;
  for (const ti::test::Structure& st : h.element_messages("ti-skelenc-waiting"))
    said = std::string(gst_structure_get_string(st.get(), "reason")).find("not a T-pose") !=
           std::string::npos;
  EXPECT_TRUE(said);
}

TEST(SkelDec, DecodesCloudsWithTheSkeleton) {
  const std::vector<Bytes> frames = encode(4, "residual-level=50");
  Decoder h;
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(h.push(frame_buffer(frames[std::size_t(k)], k)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    const ti::core::PointCloud cloud = ti::gst::cloud_from_buffer(out);
    EXPECT_GT(cloud.size(), 1000u);
    EXPECT_EQ(GST_BUFFER_PTS(out), guint64(k) * GST_SECOND / 15);
    EXPECT_FALSE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DELTA_UNIT));
    const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(out);
    ASSERT_TRUE(fit);
    EXPECT_EQ(fit->skeleton->size(), 2);
    EXPECT_EQ(fit->state, "decoded");
    const ti::core::Pose truth = ti::test::moved_pose(ti::test::CylinderBody().skeleton, 0.05 * k);
    EXPECT_LT(fit->pose.local_rotations[1].angularDistance(truth.local_rotations[1]), 1e-3);
    gst_buffer_unref(out);
  }
  EXPECT_EQ(key_requests(h), 0);
}

TEST(SkelDec, WaitsForAKeyFrameAfterALoss) {
  std::vector<bool> keys;
  const std::vector<Bytes> frames = encode(9, "key-frame-interval=6", &keys);
  Decoder h;
  // Frame 1 before the key frame 0 is dropped, so are 2 (it needs 1), 4 and 5 (after the lost
  // 3), up to the next key frame, 6.
  const std::vector<int> order = {1, 0, 2, 4, 5, 6, 7, 8};
  std::vector<int> decoded;
  for (const int k : order) {
    ASSERT_EQ(h.push(frame_buffer(frames[std::size_t(k)], k)), GST_FLOW_OK);
    if (GstBuffer* out = h.try_pull()) {
      decoded.push_back(frame_of(out));
      // The first cloud after dropped frames says so (frame 1 came before 0).
      EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT),
                frame_of(out) == 0 || frame_of(out) == 6)
          << frame_of(out);
      gst_buffer_unref(out);
    }
  }
  EXPECT_EQ(decoded, (std::vector<int>{0, 6, 7, 8}));
  EXPECT_EQ(key_requests(h), 2);  // once before the first key frame, once after it
  EXPECT_EQ(h.stat("waiting"), 4u);
}

TEST(SkelDec, AsksAgainWhileNoKeyFrameComes) {
  const std::vector<Bytes> frames = encode(2, "key-frame-interval=0");
  Decoder h;
  // Only the same delta frame, 61 times: a request at once and one every 30 frames after.
  for (int k = 0; k < 61; ++k)
    ASSERT_EQ(h.push(frame_buffer(frames[1], k)), GST_FLOW_OK);
  EXPECT_EQ(h.try_pull(), nullptr);
  EXPECT_EQ(key_requests(h), 3);
}

TEST(SkelDec, DropsCorruptFramesWithAWarning) {
  const std::vector<Bytes> frames = encode(6, "key-frame-interval=4");
  Decoder h;
  std::vector<int> decoded;
  for (int k = 0; k < 6; ++k) {
    Bytes f = frames[std::size_t(k)];
    if (k == 1)
      f[f.size() / 2] ^= 0x10;  // flipped bit
    if (k == 2)
      f.resize(f.size() / 3);  // truncated
    ASSERT_EQ(h.push(frame_buffer(f, k)), GST_FLOW_OK);
    if (GstBuffer* out = h.try_pull()) {
      decoded.push_back(frame_of(out));
      gst_buffer_unref(out);
    }
  }
  EXPECT_EQ(decoded, (std::vector<int>{0, 4, 5}));
  int warnings = 0;
  for (const std::string& w : h.warnings()) {
    EXPECT_NE(w.find("corrupt frame"), std::string::npos) << w;
    ++warnings;
  }
  // Both within a second: one warning (at most one a second), the second counted.
  EXPECT_EQ(warnings, 1);
  EXPECT_EQ(h.stat("corrupt"), 2u);
  EXPECT_GE(key_requests(h), 1);
}

TEST(SkelDec, StopsAfterMaxErrors) {
  Decoder h("max-errors=1");
  const Bytes junk(100, 0x5a);
  EXPECT_EQ(h.push(frame_buffer(junk, 0)), GST_FLOW_OK);
  EXPECT_EQ(h.push(frame_buffer(junk, 1)), GST_FLOW_ERROR);
  EXPECT_NE(h.error().find("2 corrupt frames in a row"), std::string::npos);
}

}  // namespace
