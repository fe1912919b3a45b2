// tirgbdenc and tirgbddec: bit-exact round trips of the studio with caps, timestamps and metas,
// the encoder's output and properties, RTP in between, and corrupt input to the decoder.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "gst/caps.h"
#include "gst/media_types.h"
#include "gst/pose_meta.h"
#include "studio/studio_rig.h"

namespace {

using ti::test::buffer_bytes;
using ti::test::Harness;
using ti::test::memory_bytes;
using ti::test::Pipeline;
using ti::test::stat_double;
using ti::test::stat_uint;

GstMemory* memory_of(const void* data, gsize size) {
  void* copy = g_memdup2(data, size);
  return gst_memory_new_wrapped(GstMemoryFlags(0), copy, size, 0, size, copy, g_free);
}

// A titrinocular-like frame: a blob of smooth depth with noisy colour, black elsewhere.
ti::core::RgbdFrame blob_frame(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  ti::core::RgbdFrame f(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = (x - w / 2.0) / (w / 4.0), dy = (y - h / 2.0) / (h / 3.0);
      if (dx * dx + dy * dy < 1) {
        f.depth_mm.at<std::uint16_t>(y, x) = std::uint16_t(2500 + 2 * x - y + rng() % 3);
        f.colour.at<cv::Vec3b>(y, x) = cv::Vec3b(120 + rng() % 8, 80 + rng() % 8, 60 + x % 30);
      }
    }
  return f;
}

GstBuffer* rgbd_buffer(const ti::core::RgbdFrame& f, GstClockTime pts) {
  GstBuffer* b = gst_buffer_new();
  const cv::Mat d = f.depth_mm.clone(), c = f.colour.clone();
  gst_buffer_append_memory(b, memory_of(d.data, d.total() * 2));
  gst_buffer_append_memory(b, memory_of(c.data, c.total() * 3));
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

ti::gst::ClusterStreamInfo studio_info(int w, int h, int cluster) {
  return {w, h, {15, 1}, ti::studio::make_studio_rig({.width = w, .height = h}).clusters[cluster]};
}

bool same(const ti::core::RgbdFrame& a, const ti::core::RgbdFrame& b) {
  return cv::norm(a.depth_mm, b.depth_mm, cv::NORM_INF) == 0 &&
         cv::norm(a.colour, b.colour, cv::NORM_INF) == 0;
}

// The studio's ground truth split by a tee: straight to `ref`, and through `middle` to `out`.
// Every frame must come back bit for bit, with the caps, timestamps, flags and the pose meta.
void expect_round_trip(const std::string& middle, int frames, double min_ratio) {
  Pipeline p("tistudiosrc output=rgbd cluster=4 num-buffers=" + std::to_string(frames) +
             " ! tee name=t t. ! queue ! appsink name=ref sync=false t. ! queue ! tirgbdenc "
             "name=enc ! " +
             middle + " ! tirgbddec name=dec ! appsink name=out sync=false");
  ASSERT_TRUE(p);
  GstElement* enc = p.element("enc");
  GstElement* dec = p.element("dec");
  ASSERT_NE(p.play(), GST_STATE_CHANGE_FAILURE);
  for (int i = 0; i < frames; ++i) {
    GstSample* a = p.pull_sample("ref");
    GstSample* b = p.pull_sample("out");
    ASSERT_TRUE(a && b) << "frame " << i;
    EXPECT_TRUE(gst_caps_is_equal(gst_sample_get_caps(a), gst_sample_get_caps(b))) << "frame " << i;
    GstBuffer* ba = gst_sample_get_buffer(a);
    GstBuffer* bb = gst_sample_get_buffer(b);
    EXPECT_EQ(GST_BUFFER_PTS(ba), GST_BUFFER_PTS(bb));
    ASSERT_EQ(gst_buffer_n_memory(bb), 2u);
    EXPECT_TRUE(memory_bytes(ba, 0) == memory_bytes(bb, 0)) << "depth of frame " << i;
    EXPECT_TRUE(memory_bytes(ba, 1) == memory_bytes(bb, 1)) << "colour of frame " << i;
    if (middle == "identity") {  // RTP carries neither durations nor metas
      EXPECT_EQ(GST_BUFFER_DURATION(ba), GST_BUFFER_DURATION(bb));
      EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(ba, GST_BUFFER_FLAG_DISCONT),
                GST_BUFFER_FLAG_IS_SET(bb, GST_BUFFER_FLAG_DISCONT));
      const ti::gst::PoseSample* pose = ti::gst::get_pose_meta(bb);
      ASSERT_NE(pose, nullptr);
      EXPECT_EQ(pose->t_s, ti::gst::get_pose_meta(ba)->t_s);
    }
    gst_sample_unref(a);
    gst_sample_unref(b);
  }
  EXPECT_EQ(stat_uint(enc, "frames"), guint64(frames));
  EXPECT_EQ(stat_uint(enc, "bytes-in"), guint64(frames) * 5 * 320 * 240);
  EXPECT_GT(stat_double(enc, "ratio"), min_ratio);
  EXPECT_EQ(stat_uint(dec, "frames"), guint64(frames));
  EXPECT_EQ(stat_uint(dec, "bytes-in"), stat_uint(enc, "bytes-out"));
}

}  // namespace

TEST(TiRgbdCodec, StudioRoundTripIsBitExactWithCapsTimestampsAndMetas) {
  expect_round_trip("identity", 6, 3.0);
}

// The distributed capture path: rtpgstpay carries the caps (with the calibration) in-band.
TEST(TiRgbdCodec, StudioRoundTripThroughRtp) {
  GstElementFactory* pay = gst_element_factory_find("rtpgstpay");
  if (!pay)
    GTEST_SKIP() << "rtpgstpay (gst-plugins-good) is not installed";
  gst_object_unref(pay);
  expect_round_trip("rtpgstpay ! rtpgstdepay", 3, 3.0);
}

TEST(TiRgbdCodec, EncoderOutputCapsPayloadAndProperties) {
  constexpr int kW = 64, kH = 48;
  Harness h("tirgbdenc");
  const ti::gst::ClusterStreamInfo info = studio_info(kW, kH, 2);
  h.set_src_caps(ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, info));
  const ti::core::RgbdFrame f = blob_frame(kW, kH, 1);
  GstBuffer* in = rgbd_buffer(f, 5 * GST_SECOND);
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DELTA_UNIT);
  ASSERT_EQ(h.push(in), GST_FLOW_OK);
  GstBuffer* out = h.pull();
  ASSERT_TRUE(out);
  // The same fields under the other name.
  g_autoptr(GstCaps) caps = h.output_caps();
  EXPECT_STREQ(gst_structure_get_name(gst_caps_get_structure(caps, 0)),
               ti::gst::kRgbdRlezMediaType);
  const ti::gst::ClusterStreamInfo got = ti::gst::parse_cluster_caps(caps);
  EXPECT_EQ(got.width, kW);
  EXPECT_EQ(got.height, kH);
  EXPECT_EQ(got.framerate, info.framerate);
  EXPECT_EQ(got.cluster, info.cluster);
  // One memory, a key frame, the input's timestamps, and a payload that decodes to the input.
  EXPECT_EQ(gst_buffer_n_memory(out), 1u);
  EXPECT_FALSE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DELTA_UNIT));
  EXPECT_EQ(GST_BUFFER_PTS(out), 5 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(out), GST_SECOND / 15);
  const std::vector<std::uint8_t> payload = buffer_bytes(out);
  EXPECT_EQ(std::string(payload.begin(), payload.begin() + 4), "TIRZ");
  EXPECT_TRUE(same(ti::codec::decode_rgbd_rlez(payload, kW, kH), f));
  EXPECT_EQ(payload, ti::codec::encode_rgbd_rlez(f));
  gst_buffer_unref(out);

  // Stored (level 0) is larger; lz77 at level 9 set while streaming still decodes.
  g_object_set(h.element(), "compression-level", 0, nullptr);
  ASSERT_EQ(h.push(rgbd_buffer(f, 6 * GST_SECOND)), GST_FLOW_OK);
  out = h.pull();
  const std::vector<std::uint8_t> stored = buffer_bytes(out);
  EXPECT_GT(stored.size(), 3 * payload.size() / 2);
  EXPECT_TRUE(same(ti::codec::decode_rgbd_rlez(stored, kW, kH), f));
  gst_buffer_unref(out);
  g_object_set(h.element(), "compression-level", 9, "strategy", 1 /* lz77 */, nullptr);
  ASSERT_EQ(h.push(rgbd_buffer(f, 7 * GST_SECOND)), GST_FLOW_OK);
  out = h.pull();
  EXPECT_TRUE(same(ti::codec::decode_rgbd_rlez(buffer_bytes(out), kW, kH), f));
  gst_buffer_unref(out);
  EXPECT_EQ(h.stat("frames"), 3u);
}

TEST(TiRgbdCodec, EncoderRefusesMalformedBuffers) {
  Harness h("tirgbdenc");
  h.set_src_caps(ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, studio_info(32, 24, 0)));
  GstBuffer* b = gst_buffer_new();
  const std::vector<std::uint8_t> depth(2 * 32 * 24);
  gst_buffer_append_memory(b, memory_of(depth.data(), depth.size()));
  EXPECT_EQ(h.push(b), GST_FLOW_ERROR);
  const std::string text = h.error();
  EXPECT_NE(text.find("needs two memories"), std::string::npos) << text;
  EXPECT_NE(text.find("this one has 1"), std::string::npos) << text;
}

// Corrupt, truncated and wrongly sized payloads are stream errors that say what is wrong.
TEST(TiRgbdCodec, CorruptInputToTheDecoderIsAnErrorNamingTheProblem) {
  constexpr int kW = 32, kH = 24;
  const std::vector<std::uint8_t> good = ti::codec::encode_rgbd_rlez(blob_frame(kW, kH, 3));
  std::vector<std::uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;
  const std::vector<std::uint8_t> other_size = ti::codec::encode_rgbd_rlez(blob_frame(8, 6, 3));
  const std::vector<std::pair<std::vector<std::uint8_t>, std::string>> cases = {
      {std::vector<std::uint8_t>(100, 0x55), "not an rgbd-rlez payload"},
      {std::vector<std::uint8_t>(good.begin(), good.end() - 9), "truncated"},
      {std::vector<std::uint8_t>(good.begin(), good.begin() + 5), "truncated: 5 bytes"},
      {flipped, "corrupt zlib stream"},
      {other_size, "holds a 8x6 frame, the stream is 32x24"},
  };
  for (const auto& [bytes, expected] : cases) {
    Harness h("tirgbddec");
    h.set_src_caps(ti::gst::make_cluster_caps(ti::gst::kRgbdRlezMediaType, studio_info(kW, kH, 0)));
    // A good frame first: the error names the frame that is broken.
    GstBuffer* ok = gst_buffer_new();
    gst_buffer_append_memory(ok, memory_of(good.data(), good.size()));
    ASSERT_EQ(h.push(ok), GST_FLOW_OK);
    gst_buffer_unref(h.pull());
    GstBuffer* bad = gst_buffer_new();
    gst_buffer_append_memory(bad, memory_of(bytes.data(), bytes.size()));
    EXPECT_EQ(h.push(bad), GST_FLOW_ERROR) << expected;
    GstMessage* m = gst_bus_pop_filtered(h.bus().bus(), GST_MESSAGE_ERROR);
    ASSERT_TRUE(m) << expected;
    GError* e = nullptr;
    gst_message_parse_error(m, &e, nullptr);
    EXPECT_TRUE(g_error_matches(e, GST_STREAM_ERROR, GST_STREAM_ERROR_DECODE)) << e->message;
    const std::string text = e->message;
    EXPECT_NE(text.find("Cannot decode rgbd-rlez frame 1"), std::string::npos) << text;
    EXPECT_NE(text.find(expected), std::string::npos) << text;
    g_error_free(e);
    gst_message_unref(m);
  }
}

// Caps that announce a frame larger than max-pixels are refused before anything is allocated (a
// lying stream must not make the decoder allocate gigabytes).
TEST(TiRgbdCodec, TheDecoderRefusesCapsBeyondMaxPixels) {
  for (const guint64 limit : {guint64(32 * 24 - 1), guint64(0), guint64(32 * 24)}) {
    Harness h("tirgbddec");
    g_object_set(h.element(), "max-pixels", limit, nullptr);
    h.set_src_caps(ti::gst::make_cluster_caps(ti::gst::kRgbdRlezMediaType, studio_info(32, 24, 0)));
    const std::vector<std::uint8_t> good = ti::codec::encode_rgbd_rlez(blob_frame(32, 24, 3));
    GstBuffer* b = gst_buffer_new();
    gst_buffer_append_memory(b, memory_of(good.data(), good.size()));
    const GstFlowReturn ret = h.push(b);
    const std::vector<std::string> errors = h.bus().errors();
    if (limit == 32 * 24 - 1) {
      EXPECT_NE(ret, GST_FLOW_OK);
      ASSERT_FALSE(errors.empty());
      const std::string& text = errors[0];
      EXPECT_NE(text.find("32x24 is 768 pixels, more than max-pixels (767)"), std::string::npos)
          << text;
    } else {  // 0 = no limit; or exactly the limit
      EXPECT_EQ(ret, GST_FLOW_OK) << limit;
      EXPECT_TRUE(errors.empty()) << limit;
      gst_buffer_unref(h.pull());
    }
  }
}
