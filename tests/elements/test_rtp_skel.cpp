// rtptiskelpay / rtptiskeldepay: encoded frames through RTP at MTUs from 200 to 9000 bytes, the
// in-band config, lost packets dropping what depends on them until a key frame, and the key
// frame request travelling back to the encoder.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "common/body_frame.h"
#include "common/cylinder_body.h"
#include "common/gst_helpers.h"
#include "gst/cloud_buffer.h"
#include "gst/skeleton_meta.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

using ti::test::body_frame;

// `n` frames from tiskelenc (a key frame every `interval`), as buffers.
std::vector<GstBuffer*> encoded(int n, int interval) {
  const ti::test::CylinderBody body;
  GstHarness* h = gst_harness_new("tiskelenc");
  gst_util_set_object_arg(G_OBJECT(h->element), "key-frame-interval",
                          std::to_string(interval).c_str());
  gst_harness_set_src_caps_str(h, "application/x-ti-cloud, framerate=(fraction)15/1");
  std::vector<GstBuffer*> out;
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(gst_harness_push(h, body_frame(body, k)), GST_FLOW_OK);
    out.push_back(gst_harness_pull(h));
  }
  gst_harness_teardown(h);
  return out;
}

struct Packet {
  GstBuffer* buffer;
  bool marker;
  guint32 timestamp;
  std::size_t size;
};

std::vector<Packet> pull_packets(GstHarness* h) {
  std::vector<Packet> out;
  while (GstBuffer* b = gst_harness_try_pull(h)) {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    EXPECT_TRUE(gst_rtp_buffer_map(b, GST_MAP_READ, &rtp));
    out.push_back({b, bool(gst_rtp_buffer_get_marker(&rtp)), gst_rtp_buffer_get_timestamp(&rtp),
                   gst_buffer_get_size(b)});
    gst_rtp_buffer_unmap(&rtp);
  }
  return out;
}

GstHarness* depayloader() {
  GstHarness* h = gst_harness_new("rtptiskeldepay");
  gst_harness_set_src_caps_str(h,
                               "application/x-rtp, media=(string)application, "
                               "clock-rate=(int)90000, encoding-name=(string)X-TI-SKEL, "
                               "payload=(int)96");
  return h;
}

TEST(RtpSkel, FramesRoundTripAtEveryMtuWithTheConfigBeforeKeyFrames) {
  std::vector<GstBuffer*> frames = encoded(12, 5);
  for (const int mtu : {200, 576, 1400, 9000}) {
    GstHarness* pay = gst_harness_new("rtptiskelpay");
    gst_util_set_object_arg(G_OBJECT(pay->element), "mtu", std::to_string(mtu).c_str());
    gst_util_set_object_arg(G_OBJECT(pay->element), "config-interval", "0");
    gst_harness_set_src_caps_str(pay, "application/x-ti-skel, framerate=(fraction)15/1");
    GstHarness* depay = depayloader();
    std::vector<Bytes> got;
    std::vector<bool> header;
    for (GstBuffer* f : frames) {
      ASSERT_EQ(gst_harness_push(pay, gst_buffer_ref(f)), GST_FLOW_OK);
      const std::vector<Packet> packets = pull_packets(pay);
      ASSERT_FALSE(packets.empty());
      std::size_t markers = 0;
      for (const Packet& p : packets) {
        EXPECT_LE(p.size, std::size_t(mtu));
        EXPECT_EQ(p.timestamp, packets[0].timestamp);
        markers += p.marker;
        ASSERT_EQ(gst_harness_push(depay, p.buffer), GST_FLOW_OK);
      }
      EXPECT_EQ(markers, 1u);
      EXPECT_TRUE(packets.back().marker);
      while (GstBuffer* b = gst_harness_try_pull(depay)) {
        got.push_back(ti::test::buffer_bytes(b));
        header.push_back(GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_HEADER));
        EXPECT_EQ(GST_BUFFER_PTS(b), GST_BUFFER_PTS(f));
        gst_buffer_unref(b);
      }
    }
    // Out: the config frame and the frame for each key frame (0, 5, 10), the frame alone for the
    // others, the frames' bytes exactly.
    ASSERT_EQ(got.size(), frames.size() + 3) << mtu;
    std::size_t g = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      if (k % 5 == 0) {
        EXPECT_TRUE(header[g]);
        EXPECT_EQ(got[g][5], 2) << "a config frame";
        ++g;
      }
      EXPECT_FALSE(header[g]);
      EXPECT_EQ(got[g], ti::test::buffer_bytes(frames[k])) << k << " at " << mtu;
      ++g;
    }
    // The caps carry the config for SDP.
    GstCaps* caps = gst_pad_get_current_caps(pay->sinkpad);
    ASSERT_NE(caps, nullptr);
    EXPECT_NE(gst_structure_get_string(gst_caps_get_structure(caps, 0), "config"), nullptr);
    gst_caps_unref(caps);
    gst_harness_teardown(pay);
    gst_harness_teardown(depay);
  }
  for (GstBuffer* f : frames)
    gst_buffer_unref(f);
}

// rtpjitterbuffer flags DISCONT on a packet it had given up on and then received, retransmitted,
// after all: with consecutive sequence numbers that is no loss, and the frame comes out whole. A
// real gap (a packet missing) still drops it.
TEST(RtpSkel, DiscontWithoutASequenceGapKeepsTheFrame) {
  std::vector<GstBuffer*> frames = encoded(1, 1);
  for (const bool skip_one : {false, true}) {
    GstHarness* pay = gst_harness_new("rtptiskelpay");
    gst_util_set_object_arg(G_OBJECT(pay->element), "mtu", "200");
    gst_harness_set_src_caps_str(pay, "application/x-ti-skel, framerate=(fraction)15/1");
    ASSERT_EQ(gst_harness_push(pay, gst_buffer_ref(frames[0])), GST_FLOW_OK);
    std::vector<Packet> packets = pull_packets(pay);
    ASSERT_GT(packets.size(), 6u);
    GstHarness* depay = depayloader();
    for (std::size_t i = 0; i < packets.size(); ++i) {
      GstBuffer* b = packets[i].buffer;
      if (i == packets.size() / 2) {
        if (skip_one) {
          gst_buffer_unref(b);
          continue;
        }
        b = gst_buffer_make_writable(b);
        GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT);
      }
      ASSERT_EQ(gst_harness_push(depay, b), GST_FLOW_OK);
    }
    std::vector<Bytes> got;
    while (GstBuffer* b = gst_harness_try_pull(depay)) {
      if (!GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_HEADER))
        got.push_back(ti::test::buffer_bytes(b));
      gst_buffer_unref(b);
    }
    if (skip_one) {
      EXPECT_TRUE(got.empty()) << "a frame with a packet missing came out";
    } else {
      ASSERT_EQ(got.size(), 1u);
      EXPECT_EQ(got[0], ti::test::buffer_bytes(frames[0]));
    }
    gst_harness_teardown(pay);
    gst_harness_teardown(depay);
  }
  gst_buffer_unref(frames[0]);
}

// Drops the packets numbered in `lose` (counted from the first packet the probe sees), whether
// they come alone or in buffer lists (one per frame, from the payloader).
struct Loss {
  std::set<int> lose;
  int seen = 0;
};

GstPadProbeReturn drop_packets(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* loss = static_cast<Loss*>(data);
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER)
    return loss->lose.count(loss->seen++) ? GST_PAD_PROBE_DROP : GST_PAD_PROBE_OK;
  GstBufferList* list = gst_buffer_list_make_writable(GST_PAD_PROBE_INFO_BUFFER_LIST(info));
  info->data = list;
  for (guint i = 0; i < gst_buffer_list_length(list);)
    if (loss->lose.count(loss->seen++))
      gst_buffer_list_remove(list, i, 1);
    else
      ++i;
  return GST_PAD_PROBE_OK;
}

// The whole loop in one bin, the first packet of frame 4 lost; the encoder makes a key frame
// only at the start, unless asked. Returns which frames were decoded.
std::vector<bool> run_with_loss(int mtu, guint64& encoder_keys, guint64& requests,
                                guint64& dropped) {
  const ti::test::CylinderBody body;
  GstHarness* h = gst_harness_new_parse(
      ("tiskelenc name=enc key-frame-interval=1000 ! rtptiskelpay mtu=" + std::to_string(mtu) +
       " config-interval=0 ! rtptiskeldepay name=depay ! tiskeldec name=dec")
          .c_str());
  gst_harness_set_src_caps_str(h, "application/x-ti-cloud, framerate=(fraction)15/1");
  GstElement* depay = gst_bin_get_by_name(GST_BIN(h->element), "depay");
  GstElement* enc = gst_bin_get_by_name(GST_BIN(h->element), "enc");
  GstPad* sink = gst_element_get_static_pad(depay, "sink");
  Loss loss;
  loss.lose = {0};
  std::vector<bool> decoded;
  for (int k = 0; k < 12; ++k) {
    if (k == 4)
      gst_pad_add_probe(sink,
                        GstPadProbeType(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST),
                        drop_packets, &loss, nullptr);
    EXPECT_EQ(gst_harness_push(h, body_frame(body, k)), GST_FLOW_OK);
    GstBuffer* out = gst_harness_try_pull(h);
    decoded.push_back(out != nullptr);
    if (out)
      gst_buffer_unref(out);
  }
  GstStructure* es = nullptr;
  g_object_get(enc, "stats", &es, nullptr);
  EXPECT_TRUE(gst_structure_get_uint64(es, "key-frames", &encoder_keys));
  gst_structure_free(es);
  GstStructure* ds = nullptr;
  g_object_get(depay, "stats", &ds, nullptr);
  EXPECT_TRUE(gst_structure_get_uint64(ds, "key-requests", &requests));
  EXPECT_TRUE(gst_structure_get_uint64(ds, "dropped", &dropped));
  gst_structure_free(ds);
  gst_object_unref(sink);
  gst_object_unref(enc);
  gst_object_unref(depay);
  gst_harness_teardown(h);
  return decoded;
}

TEST(RtpSkel, ALostPacketBringsAKeyFrameFromTheEncoder) {
  guint64 keys = 0, requests = 0, dropped = 0;
  // At an MTU of 200 a delta frame takes several packets: the rest of frame 4 is dropped as it
  // comes, the request reaches the encoder before frame 5, which is a key frame.
  EXPECT_EQ(
      run_with_loss(200, keys, requests, dropped),
      (std::vector<bool>{true, true, true, true, false, true, true, true, true, true, true, true}));
  EXPECT_EQ(keys, 2u);
  EXPECT_EQ(requests, 1u);
  EXPECT_GE(dropped, 1u);
  // At 1400 a delta frame is one packet: losing it loses the whole frame, which only the number
  // of frame 5 shows; frame 5 is dropped and 6 is the key frame.
  EXPECT_EQ(run_with_loss(1400, keys, requests, dropped),
            (std::vector<bool>{true, true, true, true, false, false, true, true, true, true, true,
                               true}));
  EXPECT_EQ(keys, 2u);
  EXPECT_EQ(requests, 1u);
  EXPECT_EQ(dropped, 1u);
}

TEST(RtpSkel, AMalformedPacketIsDroppedWithAWarning) {
  GstHarness* depay = depayloader();
  GstBus* bus = gst_bus_new();
  gst_element_set_bus(depay->element, bus);
  // An RTP packet whose payload header says version 3.
  GstBuffer* b = gst_rtp_buffer_new_allocate(20, 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
  gst_rtp_buffer_set_payload_type(&rtp, 96);
  auto* p = static_cast<std::uint8_t*>(gst_rtp_buffer_get_payload(&rtp));
  std::fill_n(p, 20, 0);
  p[0] = 0xc8;
  gst_rtp_buffer_unmap(&rtp);
  EXPECT_EQ(gst_harness_push(depay, b), GST_FLOW_OK);
  EXPECT_EQ(gst_harness_try_pull(depay), nullptr);
  GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_WARNING);
  ASSERT_NE(m, nullptr);
  GError* e = nullptr;
  gst_message_parse_warning(m, &e, nullptr);
  const std::string text = e->message;
  g_error_free(e);
  gst_message_unref(m);
  EXPECT_NE(text.find("version"), std::string::npos) << text;
  gst_element_set_bus(depay->element, nullptr);
  gst_object_unref(bus);
  gst_harness_teardown(depay);
}

}  // namespace
