// rtptiskelpay / rtptiskeldepay: encoded frames through RTP at MTUs from 200 to 9000 bytes, the
// in-band config, lost packets dropping what depends on them until a key frame, the key frame
// request travelling back to the encoder, and the payloader's pacing on a test clock (waits
// where lib/rtp/pacing.h plans them, ended by a flush, a pause or a stop).
#include <gst/check/gstharness.h>
#include <gst/check/gsttestclock.h>
#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <thread>
#include <vector>

#include "codec/skel_bitstream.h"
#include "common/body_frame.h"
#include "common/cylinder_body.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "gst/cloud_buffer.h"
#include "gst/skeleton_meta.h"
#include "rtp/pacing.h"
#include "rtp/skel_rtp.h"

namespace {

using Bytes = std::vector<std::uint8_t>;

using ti::test::body_frame;
using ti::test::Harness;

// `n` frames from tiskelenc (a key frame every `interval`), as buffers.
std::vector<GstBuffer*> encoded(int n, int interval) {
  const ti::test::CylinderBody body;
  Harness h("tiskelenc", "key-frame-interval=" + std::to_string(interval));
  h.set_src_caps("application/x-ti-cloud, framerate=(fraction)15/1");
  std::vector<GstBuffer*> out;
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    out.push_back(h.pull());
  }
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

struct Depayloader : Harness {
  Depayloader() : Harness("rtptiskeldepay") {
    set_src_caps(
        "application/x-rtp, media=(string)application, clock-rate=(int)90000, "
        "encoding-name=(string)X-TI-SKEL, payload=(int)96");
  }
};

TEST(RtpSkel, FramesRoundTripAtEveryMtuWithTheConfigBeforeKeyFrames) {
  std::vector<GstBuffer*> frames = encoded(12, 5);
  for (const int mtu : {200, 576, 1400, 9000}) {
    // The harness's test clock stands still: paced frames would wait for it.
    Harness pay("rtptiskelpay", "mtu=" + std::to_string(mtu) + " config-interval=0 pacing=0");
    pay.set_src_caps("application/x-ti-skel, framerate=(fraction)15/1");
    Depayloader depay;
    std::vector<Bytes> got;
    std::vector<bool> header;
    for (GstBuffer* f : frames) {
      ASSERT_EQ(pay.push(gst_buffer_ref(f)), GST_FLOW_OK);
      const std::vector<Packet> packets = pull_packets(pay.get());
      ASSERT_FALSE(packets.empty());
      std::size_t markers = 0;
      for (const Packet& p : packets) {
        EXPECT_LE(p.size, std::size_t(mtu));
        EXPECT_EQ(p.timestamp, packets[0].timestamp);
        markers += p.marker;
        ASSERT_EQ(depay.push(p.buffer), GST_FLOW_OK);
      }
      EXPECT_EQ(markers, 1u);
      EXPECT_TRUE(packets.back().marker);
      while (GstBuffer* b = depay.try_pull()) {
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
    GstCaps* caps = pay.output_caps();
    ASSERT_NE(caps, nullptr);
    EXPECT_NE(gst_structure_get_string(gst_caps_get_structure(caps, 0), "config"), nullptr);
    gst_caps_unref(caps);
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
    Harness pay("rtptiskelpay", "mtu=200 pacing=0");
    pay.set_src_caps("application/x-ti-skel, framerate=(fraction)15/1");
    ASSERT_EQ(pay.push(gst_buffer_ref(frames[0])), GST_FLOW_OK);
    std::vector<Packet> packets = pull_packets(pay.get());
    ASSERT_GT(packets.size(), 6u);
    Depayloader depay;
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
      ASSERT_EQ(depay.push(b), GST_FLOW_OK);
    }
    std::vector<Bytes> got;
    while (GstBuffer* b = depay.try_pull()) {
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
  Loss loss;  // before the harness: its probe reads it until the harness is torn down
  loss.lose = {0};
  Harness h("tiskelenc name=enc key-frame-interval=1000 ! rtptiskelpay mtu=" + std::to_string(mtu) +
            " config-interval=0 pacing=0 ! rtptiskeldepay name=depay ! tiskeldec name=dec");
  h.set_src_caps("application/x-ti-cloud, framerate=(fraction)15/1");
  const ti::test::ObjectPtr<GstElement> depay(gst_bin_get_by_name(GST_BIN(h.element()), "depay"));
  const ti::test::ObjectPtr<GstElement> enc(gst_bin_get_by_name(GST_BIN(h.element()), "enc"));
  const ti::test::ObjectPtr<GstPad> sink(gst_element_get_static_pad(depay.get(), "sink"));
  std::vector<bool> decoded;
  for (int k = 0; k < 12; ++k) {
    if (k == 4)
      gst_pad_add_probe(sink.get(),
                        GstPadProbeType(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST),
                        drop_packets, &loss, nullptr);
    EXPECT_EQ(h.push(body_frame(body, k)), GST_FLOW_OK);
    GstBuffer* out = h.try_pull();
    decoded.push_back(out != nullptr);
    if (out)
      gst_buffer_unref(out);
  }
  encoder_keys = ti::test::stat_uint(enc.get(), "key-frames");
  requests = ti::test::stat_uint(depay.get(), "key-requests");
  dropped = ti::test::stat_uint(depay.get(), "dropped");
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
  Depayloader depay;
  // An RTP packet whose payload header says version 3.
  GstBuffer* b = gst_rtp_buffer_new_allocate(20, 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
  gst_rtp_buffer_set_payload_type(&rtp, 96);
  auto* p = static_cast<std::uint8_t*>(gst_rtp_buffer_get_payload(&rtp));
  std::fill_n(p, 20, 0);
  p[0] = 0xc8;
  gst_rtp_buffer_unmap(&rtp);
  EXPECT_EQ(depay.push(b), GST_FLOW_OK);
  EXPECT_EQ(depay.try_pull(), nullptr);
  const std::vector<std::string> warnings = depay.warnings();
  ASSERT_FALSE(warnings.empty());
  const std::string& text = warnings[0];
  EXPECT_NE(text.find("version"), std::string::npos) << text;
}

GstClockTime pts(int k) {
  return guint64(k) * GST_SECOND / 15;
}

// A delta frame of the bitstream with `body_bytes` of body (the payloader reads only its header),
// frame k at 15 frames/s.
GstBuffer* delta_frame(std::size_t body_bytes, int k) {
  std::vector<std::uint8_t> f;
  ti::codec::begin_frame(f, ti::codec::SkelFrameType::kDelta, std::uint32_t(k));
  for (std::size_t i = 0; i < body_bytes; ++i)
    f.push_back(std::uint8_t(i * 7 + k));
  ti::codec::end_frame(f);
  GstBuffer* b = gst_buffer_new_memdup(f.data(), f.size());
  GST_BUFFER_PTS(b) = pts(k);
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

// The sizes of the RTP packets of a frame unit at the default MTU.
std::vector<std::size_t> packet_sizes(GstBuffer* frame) {
  std::vector<std::size_t> out;
  for (const ti::rtp::Fragment& f : ti::rtp::plan_fragments(
           gst_buffer_get_size(frame), false, false, 0, ti::rtp::max_payload_for_mtu(1400)))
    out.push_back(ti::rtp::kRtpHeaderBytes + ti::rtp::kSkelPayloadHeaderBytes + f.size);
  return out;
}

// rtptiskelpay at its default pacing.
struct PacedPayloader : Harness {
  PacedPayloader() : Harness("rtptiskelpay") {
    set_src_caps("application/x-ti-skel, framerate=(fraction)15/1");
  }
};

// Releases the waits for groups 1, 2, ... on the test clock, checking that each is for `start` +
// the group's offset and that the groups before it, and only they, are out.
void release_groups(GstHarness* h, GstClockTime start,
                    const std::vector<ti::rtp::PacketGroup>& groups) {
  GstTestClock* clock = gst_harness_get_testclock(h);
  for (std::size_t g = 1; g < groups.size(); ++g) {
    GstClockID id = nullptr;
    gst_test_clock_wait_for_next_pending_id(clock, &id);
    const GstClockTime at = gst_clock_id_get_time(id);
    EXPECT_EQ(at, start + groups[g].offset_ns) << "group " << g;
    EXPECT_EQ(gst_harness_buffers_in_queue(h), groups[g].first) << "group " << g;
    gst_test_clock_set_time(clock, at);
    GstClockID done = gst_test_clock_process_next_clock_id(clock);
    EXPECT_EQ(done, id);
    if (done)
      gst_clock_id_unref(done);
    gst_clock_id_unref(id);
  }
  gst_object_unref(clock);
}

// Pushes `frame` from another thread and releases its waits (release_groups). Returns the
// packets pulled.
std::vector<Packet> push_paced(GstHarness* h, GstBuffer* frame, GstClockTime start,
                               const std::vector<ti::rtp::PacketGroup>& groups) {
  GstFlowReturn ret = GST_FLOW_ERROR;
  std::thread pusher([&] { ret = gst_harness_push(h, frame); });
  release_groups(h, start, groups);
  pusher.join();
  EXPECT_EQ(ret, GST_FLOW_OK);
  GstTestClock* clock = gst_harness_get_testclock(h);
  EXPECT_FALSE(gst_test_clock_peek_next_pending_id(clock, nullptr)) << "a wait too many";
  gst_object_unref(clock);
  return pull_packets(h);
}

TEST(RtpSkelPacing, AFrameIsSpreadOverHalfItsIntervalAndALateOneOverWhatIsLeft) {
  PacedPayloader h;
  GstTestClock* clock = gst_harness_get_testclock(h.get());
  const GstClockTime base = gst_element_get_base_time(h.element()), frame = GST_SECOND / 15;
  ASSERT_EQ(base, 0u);
  // 100 kB at PTS 0, the clock at 0: due now, 6 groups over 33.3 ms (at least 16 kB each).
  GstBuffer* f0 = delta_frame(100'000, 0);
  const std::vector<std::size_t> sizes = packet_sizes(f0);
  const std::vector<ti::rtp::PacketGroup> whole = ti::rtp::plan_pacing(sizes, frame / 2);
  ASSERT_EQ(whole.size(), 6u);
  std::vector<Packet> packets = push_paced(h.get(), f0, 0, whole);
  ASSERT_EQ(packets.size(), sizes.size());
  for (std::size_t i = 0; i < packets.size(); ++i) {
    EXPECT_EQ(packets[i].size, sizes[i]);
    EXPECT_EQ(packets[i].timestamp, packets[0].timestamp) << "one RTP timestamp per frame";
    EXPECT_EQ(packets[i].marker, i + 1 == packets.size());
    gst_buffer_unref(packets[i].buffer);
  }
  // Frame 1 comes 10 ms after it is due: its groups are spread over the 23.3 ms left.
  const GstClockTime late = pts(1) + 10 * GST_MSECOND;
  gst_test_clock_set_time(clock, late);
  const std::vector<ti::rtp::PacketGroup> rest =
      ti::rtp::plan_pacing(sizes, frame / 2 - 10 * GST_MSECOND);
  ASSERT_GT(rest.size(), 1u);
  packets = push_paced(h.get(), delta_frame(100'000, 1), late, rest);
  EXPECT_EQ(packets.size(), sizes.size());
  for (const Packet& p : packets)
    gst_buffer_unref(p.buffer);
  // Frame 2 after its window: at once. Frame 3, 5 ms early, waits for its time.
  gst_test_clock_set_time(clock, pts(2) + 40 * GST_MSECOND);
  packets = push_paced(h.get(), delta_frame(100'000, 2), 0, {{0, sizes.size(), 0}});
  EXPECT_EQ(packets.size(), sizes.size());
  for (const Packet& p : packets)
    gst_buffer_unref(p.buffer);
  gst_test_clock_set_time(clock, pts(3) - 5 * GST_MSECOND);
  std::vector<ti::rtp::PacketGroup> early = whole;
  early.insert(early.begin(), {0, 0, 0});  // the wait for the first group
  packets = push_paced(h.get(), delta_frame(100'000, 3), pts(3), early);
  EXPECT_EQ(packets.size(), sizes.size());
  for (const Packet& p : packets)
    gst_buffer_unref(p.buffer);
  // A small frame (one group) goes at once, unpaced.
  gst_test_clock_set_time(clock, pts(4));
  packets = push_paced(h.get(), delta_frame(10'000, 4), 0, {{0, 8, 0}});
  EXPECT_EQ(packets.size(), 8u);
  for (const Packet& p : packets)
    gst_buffer_unref(p.buffer);
  EXPECT_EQ(h.stat("frames"), 5u);
  EXPECT_EQ(h.stat("paced-frames"), 3u);
  EXPECT_EQ(h.stat("late-frames"), 1u);
  const double wait_ms = ti::test::stat_double(h.element(), "wait-ms");
  // The waits of frames 0 and 1 up to their last groups, and frame 3's 5 ms and its groups.
  const double expected = double(whole.back().offset_ns + rest.back().offset_ns + 5 * GST_MSECOND +
                                 whole.back().offset_ns) /
                          double(GST_MSECOND);
  EXPECT_NEAR(wait_ms, expected, 1e-6);
  gst_object_unref(clock);
}

// A wait that ends 3 ms late (a busy machine): that group goes, and the rest is spread over what
// is left of the window instead of following at once.
TEST(RtpSkelPacing, AWaitThatEndsLateSpreadsTheRestOverWhatIsLeft) {
  PacedPayloader h;
  GstTestClock* clock = gst_harness_get_testclock(h.get());
  GstBuffer* f = delta_frame(100'000, 0);
  const std::vector<std::size_t> sizes = packet_sizes(f);
  const GstClockTime window = GST_SECOND / 30;
  const std::vector<ti::rtp::PacketGroup> whole = ti::rtp::plan_pacing(sizes, window);
  GstFlowReturn ret = GST_FLOW_ERROR;
  std::thread pusher([&] { ret = h.push(f); });
  GstClockID id = nullptr;
  gst_test_clock_wait_for_next_pending_id(clock, &id);
  EXPECT_EQ(gst_clock_id_get_time(id), whole[1].offset_ns);
  const GstClockTime now = whole[1].offset_ns + 3 * GST_MSECOND;
  gst_test_clock_set_time(clock, now);
  GstClockID done = gst_test_clock_process_next_clock_id(clock);
  EXPECT_EQ(done, id);
  gst_clock_id_unref(done);
  gst_clock_id_unref(id);
  const std::vector<ti::rtp::PacketGroup> rest =
      ti::rtp::plan_rest(sizes, whole[1].first, now, window);
  ASSERT_GT(rest.size(), 1u);
  ASSERT_LT(rest[1].offset_ns, window - now);
  release_groups(h.get(), now, rest);
  pusher.join();
  EXPECT_EQ(ret, GST_FLOW_OK);
  EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), sizes.size());
  gst_object_unref(clock);
}

// How a wait in progress ends: a flush drops the rest of the frame, a pause sends it at once, a
// stop returns; none of them hangs.
TEST(RtpSkelPacing, AWaitEndsOnAFlushAPauseAndAStop) {
  for (const char* how : {"flush", "pause", "stop"}) {
    PacedPayloader h;
    GstTestClock* clock = gst_harness_get_testclock(h.get());
    GstBuffer* f = delta_frame(100'000, 0);
    const std::vector<ti::rtp::PacketGroup> groups =
        ti::rtp::plan_pacing(packet_sizes(f), GST_SECOND / 30);
    const std::size_t n = packet_sizes(f).size();
    GstFlowReturn ret = GST_FLOW_ERROR;
    std::thread pusher([&] { ret = h.push(f); });
    gst_test_clock_wait_for_next_pending_id(clock, nullptr);  // group 1's
    const std::string what = how;
    if (what == "flush") {
      EXPECT_TRUE(h.push_event(gst_event_new_flush_start()));
    } else {
      EXPECT_EQ(
          gst_element_set_state(h.element(), what == "pause" ? GST_STATE_PAUSED : GST_STATE_READY),
          GST_STATE_CHANGE_SUCCESS);
    }
    pusher.join();
    if (what == "flush") {
      EXPECT_EQ(ret, GST_FLOW_FLUSHING);
      EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), groups[1].first) << "the first group only";
    } else if (what == "pause") {
      EXPECT_EQ(ret, GST_FLOW_OK);
      EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), n) << "the rest at once";
    } else {
      EXPECT_TRUE(ret == GST_FLOW_FLUSHING || ret == GST_FLOW_OK) << gst_flow_get_name(ret);
    }
    gst_object_unref(clock);
  }
}

// Outside PLAYING nothing waits: a sink prerolls the first group and the rest follows at once
// when still not PLAYING.
TEST(RtpSkelPacing, NotPlayingSendsAtOnce) {
  PacedPayloader h;
  ASSERT_EQ(gst_element_set_state(h.element(), GST_STATE_PAUSED), GST_STATE_CHANGE_SUCCESS);
  GstBuffer* f = delta_frame(100'000, 0);
  const std::size_t n = packet_sizes(f).size();
  EXPECT_EQ(h.push(f), GST_FLOW_OK);
  EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), n);
}

}  // namespace

namespace {

// An RTP packet of SSRC `ssrc` carrying a one-fragment X-TI-SKEL unit.
GstBuffer* skel_packet(guint32 ssrc, guint16 seq, guint8 pt = 96) {
  GstBuffer* b = gst_rtp_buffer_new_allocate(ti::rtp::kSkelPayloadHeaderBytes + 4, 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
  gst_rtp_buffer_set_payload_type(&rtp, pt);
  gst_rtp_buffer_set_ssrc(&rtp, ssrc);
  gst_rtp_buffer_set_seq(&rtp, seq);
  auto* p = static_cast<std::uint8_t*>(gst_rtp_buffer_get_payload(&rtp));
  std::fill_n(p, ti::rtp::kSkelPayloadHeaderBytes + 4, 0);
  ti::rtp::write_payload_header({false, false, true, true, seq, 0},
                                {p, ti::rtp::kSkelPayloadHeaderBytes});
  gst_rtp_buffer_unmap(&rtp);
  return b;
}

guint32 ssrc_of(GstBuffer* b) {
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  EXPECT_TRUE(gst_rtp_buffer_map(b, GST_MAP_READ, &rtp));
  const guint32 ssrc = gst_rtp_buffer_get_ssrc(&rtp);
  gst_rtp_buffer_unmap(&rtp);
  return ssrc;
}

}  // namespace

TEST(RtpSkelGuard, OneSenderPassesWholeAndEverythingElseIsDroppedCountedAndWarnedOnce) {
  Harness guard("rtptiskelguard");
  guard.set_src_caps(
      "application/x-rtp, media=(string)application, clock-rate=(int)90000, "
      "encoding-name=(string)X-TI-SKEL, payload=(int)96");
  // The sender's probation: held, then passed with the packet that ends it, in order.
  for (guint16 seq = 10; seq < 13; ++seq)
    EXPECT_EQ(guard.push(skel_packet(0x5eed, seq)), GST_FLOW_OK);
  for (guint16 seq = 10; seq < 13; ++seq) {
    GstBuffer* b = guard.try_pull();
    ASSERT_NE(b, nullptr) << seq;
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    ASSERT_TRUE(gst_rtp_buffer_map(b, GST_MAP_READ, &rtp));
    EXPECT_EQ(gst_rtp_buffer_get_seq(&rtp), seq);
    gst_rtp_buffer_unmap(&rtp);
    gst_buffer_unref(b);
  }
  // A thousand packets of other SSRCs, of garbage and of another payload type, among the
  // sender's own: only the sender's pass.
  guint16 seq = 13;
  for (int i = 0; i < 1000; ++i) {
    guard.push(skel_packet(guint32(1000 + i), guint16(i)));
    guard.push(gst_buffer_new_memdup("garbage!", 8));
    guard.push(skel_packet(0x5eed, guint16(i), 33));
    if (i % 10 == 0)
      guard.push(skel_packet(0x5eed, seq++));
  }
  int passed = 0;
  while (GstBuffer* b = guard.try_pull()) {
    EXPECT_EQ(ssrc_of(b), 0x5eedu);
    gst_buffer_unref(b);
    ++passed;
  }
  EXPECT_EQ(passed, 100);
  GstStructure* stats = nullptr;
  g_object_get(guard.element(), "stats", &stats, nullptr);
  guint64 other = 0, not_rtp = 0, payload_type = 0, senders = 0;
  gst_structure_get_uint64(stats, "other-sender", &other);
  gst_structure_get_uint64(stats, "not-rtp", &not_rtp);
  gst_structure_get_uint64(stats, "payload-type", &payload_type);
  gst_structure_get_uint64(stats, "senders", &senders);
  gst_structure_free(stats);
  EXPECT_EQ(other, 1000u);
  EXPECT_EQ(not_rtp, 1000u);
  EXPECT_EQ(payload_type, 1000u);
  EXPECT_EQ(senders, 1u);
  // At most one warning a second per kind: three kinds, in well under a second.
  const std::vector<std::string> warnings = guard.warnings();
  EXPECT_GE(warnings.size(), 1u);
  EXPECT_LE(warnings.size(), 3u);
}

TEST(RtpSkel, ANewSsrcStartsTheStreamAgainAndTheKeyFrameRequestNamesIt) {
  Depayloader depay;
  const std::vector<GstBuffer*> frames = encoded(4, 2);  // key, delta, key, delta
  Harness pay("rtptiskelpay", "config-interval=0 pacing=0");
  pay.set_src_caps("application/x-ti-skel, framerate=(fraction)15/1");
  std::vector<std::vector<GstBuffer*>> packets;  // per frame
  for (GstBuffer* f : frames) {
    EXPECT_EQ(pay.push(gst_buffer_ref(f)), GST_FLOW_OK);
    packets.emplace_back();
    for (const Packet& p : pull_packets(pay.get()))
      packets.back().push_back(p.buffer);
  }
  // Frame 0 from the first sender, then frames 1-3 from a restarted one: another SSRC.
  for (GstBuffer* b : packets[0])
    depay.push(b);
  while (GstBuffer* b = depay.try_pull())
    gst_buffer_unref(b);
  GstHarness* h = depay.get();
  while (GstEvent* e = gst_harness_try_pull_upstream_event(h))
    gst_event_unref(e);
  for (std::size_t f = 1; f < packets.size(); ++f)
    for (GstBuffer* b : packets[f]) {
      b = gst_buffer_make_writable(b);
      GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
      gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
      gst_rtp_buffer_set_ssrc(&rtp, 0xbeef);
      gst_rtp_buffer_unmap(&rtp);
      depay.push(b);
      if (f == 1) {  // the delta frame of the new sender waits; the request names it
        EXPECT_EQ(depay.try_pull(), nullptr);
      }
    }
  GstEvent* request = nullptr;
  while (GstEvent* e = gst_harness_try_pull_upstream_event(h)) {
    if (!request && gst_video_event_is_force_key_unit(e))
      request = gst_event_ref(e);
    gst_event_unref(e);
  }
  ASSERT_NE(request, nullptr);
  guint ssrc = 0, payload = 0;
  EXPECT_TRUE(gst_structure_get_uint(gst_event_get_structure(request), "ssrc", &ssrc));
  EXPECT_TRUE(gst_structure_get_uint(gst_event_get_structure(request), "payload", &payload));
  EXPECT_EQ(ssrc, 0xbeefu);
  EXPECT_EQ(payload, 96u);
  gst_event_unref(request);
  // From its key frame on, its frames pass (and the config before the key frame).
  std::vector<guint64> out;
  while (GstBuffer* b = depay.try_pull()) {
    if (!GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_HEADER))
      out.push_back(ti::codec::parse_frame_header(ti::test::buffer_bytes(b)).frame_number);
    gst_buffer_unref(b);
  }
  EXPECT_EQ(out, (std::vector<guint64>{2, 3}));
  for (GstBuffer* f : frames)
    gst_buffer_unref(f);
}

TEST(RtpSkelGuard, TheRtcpGuardLetsInReportsOfABoundedSetOfSsrcs) {
  Harness guard("rtptiskelrtcpguard");
  guard.set_src_caps("application/x-rtcp");
  const auto report = [](guint32 ssrc) {
    GstBuffer* b = gst_rtcp_buffer_new(1400);
    GstRTCPBuffer rtcp = GST_RTCP_BUFFER_INIT;
    gst_rtcp_buffer_map(b, GST_MAP_READWRITE, &rtcp);
    GstRTCPPacket packet;
    gst_rtcp_buffer_add_packet(&rtcp, GST_RTCP_TYPE_SR, &packet);
    gst_rtcp_packet_sr_set_sender_info(&packet, ssrc, 0, 0, 0, 0);
    gst_rtcp_buffer_unmap(&rtcp);
    return b;
  };
  guard.push(report(1));
  EXPECT_EQ(guard.try_pull(), nullptr);  // its probation
  guard.push(report(1));
  GstBuffer* b = guard.try_pull();
  EXPECT_NE(b, nullptr);
  if (b)
    gst_buffer_unref(b);
  for (guint32 i = 0; i < 1000; ++i)
    guard.push(report(100 + i));
  guard.push(gst_buffer_new_memdup("not rtcp", 8));
  EXPECT_EQ(guard.try_pull(), nullptr);
  EXPECT_EQ(guard.stat("unknown"), 1001u);
  EXPECT_EQ(guard.stat("malformed"), 1u);
  EXPECT_EQ(guard.stat("sources"), 1u);
  EXPECT_LE(guard.warnings().size(), 1u);
}
