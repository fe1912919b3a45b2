// lib/rtp: the X-TI-SKEL payload header, fragmentation for MTUs from 200 to 9000 bytes and frames
// from 1 byte to 500 KB, and the receiver's rules under loss (docs/rtp-payload.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "rtp/skel_rtp.h"

using namespace ti::rtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes random_bytes(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes b(n);
  for (auto& v : b)
    v = std::uint8_t(rng());
  return b;
}

// The payloads of one unit.
std::vector<Bytes> packets(const Bytes& unit, bool key, bool config, std::uint16_t frame,
                           std::size_t mtu) {
  std::vector<Bytes> out;
  for (const Fragment& f :
       plan_fragments(unit.size(), key, config, frame, max_payload_for_mtu(mtu))) {
    Bytes p(kSkelPayloadHeaderBytes + f.size);
    write_payload_header(f.header, p);
    std::copy_n(unit.begin() + std::ptrdiff_t(f.offset), f.size,
                p.begin() + std::ptrdiff_t(kSkelPayloadHeaderBytes));
    out.push_back(std::move(p));
  }
  return out;
}

TEST(SkelPayloadHeader, RoundTripsEveryFieldAndRefusesBadOnes) {
  for (int flags = 0; flags < 16; ++flags)
    for (const std::uint32_t offset : {0u, 1u, 1380u, 0x12345678u, 0xffffffffu}) {
      SkelPayloadHeader h{bool(flags & 1),
                          bool(flags & 2),
                          bool(flags & 4),
                          bool(flags & 8),
                          std::uint16_t(0xbeef + flags),
                          offset};
      if (h.start && offset != 0)
        continue;
      Bytes p(kSkelPayloadHeaderBytes + 1, 0);
      write_payload_header(h, p);
      EXPECT_EQ(parse_payload_header(p), h);
    }
  // Network byte order, as the spec draws it.
  Bytes p(9, 0);
  write_payload_header({true, false, true, false, 0x0102, 0}, p);
  EXPECT_EQ(p[0], 0x28);
  EXPECT_EQ(p[2], 0x01);
  EXPECT_EQ(p[3], 0x02);
  write_payload_header({false, false, false, true, 0, 0x01020304}, p);
  EXPECT_EQ(p[4], 0x01);
  EXPECT_EQ(p[7], 0x04);
  EXPECT_THROW(parse_payload_header(Bytes(8, 0)), ti::core::Error);  // no fragment
  Bytes bad = p;
  bad[0] |= 0x40;  // version 1
  EXPECT_THROW(parse_payload_header(bad), ti::core::Error);
  bad = p;
  bad[0] |= 0x01;  // reserved
  EXPECT_THROW(parse_payload_header(bad), ti::core::Error);
  bad = p;
  bad[1] = 1;
  EXPECT_THROW(parse_payload_header(bad), ti::core::Error);
  bad = p;
  bad[0] |= 0x08;  // start, at offset 0x01020304
  EXPECT_THROW(parse_payload_header(bad), ti::core::Error);
}

TEST(SkelFragments, EveryFrameSizeAndMtuRoundTrips) {
  EXPECT_THROW(plan_fragments(0, true, false, 0, 1400), ti::core::Error);
  EXPECT_THROW(plan_fragments(10, true, false, 0, kSkelPayloadHeaderBytes), ti::core::Error);
  for (const std::size_t mtu : {200u, 576u, 1400u, 1500u, 9000u}) {
    const std::size_t room = mtu - kRtpHeaderBytes - kSkelPayloadHeaderBytes;
    for (const std::size_t size : {std::size_t(1), std::size_t(2), room - 1, room, room + 1,
                                   std::size_t(9000), std::size_t(65536), std::size_t(500000)}) {
      const Bytes unit = random_bytes(size, std::uint32_t(size + mtu));
      const std::vector<Bytes> p = packets(unit, true, false, 7, mtu);
      ASSERT_EQ(p.size(), (size + room - 1) / room) << size << " at " << mtu;
      SkelReassembler r;
      for (std::size_t i = 0; i < p.size(); ++i) {
        EXPECT_LE(p[i].size() + kRtpHeaderBytes, mtu);
        const ReassemblyResult out = r.push(p[i], 1000, false);
        EXPECT_EQ(out.dropped, 0u);
        EXPECT_FALSE(out.request_key_frame);
        if (i + 1 < p.size()) {
          EXPECT_TRUE(out.units.empty());
          continue;
        }
        ASSERT_EQ(out.units.size(), 1u) << size << " at " << mtu;
        EXPECT_EQ(out.units[0].bytes, unit);
        EXPECT_TRUE(out.units[0].key);
        EXPECT_EQ(out.units[0].frame_number, 7);
        EXPECT_EQ(out.units[0].timestamp, 1000u);
      }
    }
  }
}

// A stream: a key frame every 10 frames, each frame a few packets, with a config unit before
// every key frame.
struct Sent {
  std::vector<Bytes> payloads;
  std::vector<std::uint32_t> timestamps;
  std::vector<int> frame_of;  // per packet: its frame, -1 for a config unit's
  std::vector<Bytes> frames;
};

Sent make_stream(int frames, std::size_t mtu) {
  Sent s;
  const Bytes config = random_bytes(300, 1);
  for (int f = 0; f < frames; ++f) {
    const bool key = f % 10 == 0;
    const std::uint32_t ts = std::uint32_t(f) * 6000;  // 15 frames/s
    if (key)
      for (Bytes& p : packets(config, true, true, std::uint16_t(f), mtu)) {
        s.payloads.push_back(std::move(p));
        s.timestamps.push_back(ts);
        s.frame_of.push_back(-1);
      }
    s.frames.push_back(
        random_bytes(key ? 5000 : 1000 + std::size_t(f % 7) * 300, std::uint32_t(100 + f)));
    for (Bytes& p : packets(s.frames.back(), key, false, std::uint16_t(f), mtu)) {
      s.payloads.push_back(std::move(p));
      s.timestamps.push_back(ts);
      s.frame_of.push_back(f);
    }
  }
  return s;
}

TEST(SkelReassembler, RandomLossNeverPassesABrokenChainAndRecoversAtTheNextKeyFrame) {
  constexpr int kFrames = 300;
  const Sent s = make_stream(kFrames, 576);
  std::mt19937 rng(5);
  std::bernoulli_distribution lose(0.05);
  std::vector<bool> lost(s.payloads.size());
  std::vector<bool> complete(kFrames, true);
  for (std::size_t i = 0; i < s.payloads.size(); ++i) {
    lost[i] = lose(rng);
    if (lost[i] && s.frame_of[i] >= 0)
      complete[std::size_t(s.frame_of[i])] = false;
  }
  // What a receiver may pass on: a complete frame after a complete key frame with no incomplete
  // frame between them.
  std::vector<bool> expected(kFrames, false);
  bool chain = false;
  for (int f = 0; f < kFrames; ++f) {
    chain = complete[std::size_t(f)] && (chain || f % 10 == 0);
    expected[std::size_t(f)] = chain;
  }
  SkelReassembler r;
  std::vector<bool> got(kFrames, false);
  std::size_t configs = 0, requests = 0, dropped = 0;
  int previous = -1;
  for (std::size_t i = 0; i < s.payloads.size(); ++i) {
    if (lost[i])
      continue;
    // The base depayloader marks the packet after a gap in the sequence numbers.
    const ReassemblyResult out = r.push(s.payloads[i], s.timestamps[i], i > 0 && lost[i - 1]);
    requests += out.request_key_frame;
    dropped += out.dropped;
    if (out.dropped) {
      EXPECT_FALSE(out.problem.empty());
    }
    for (const SkelUnit& u : out.units) {
      if (u.config) {
        ++configs;
        continue;
      }
      ASSERT_LT(int(u.frame_number), kFrames);
      EXPECT_EQ(u.bytes, s.frames[u.frame_number]) << "frame " << u.frame_number;
      EXPECT_EQ(u.timestamp, std::uint32_t(u.frame_number) * 6000);
      got[u.frame_number] = true;
      EXPECT_EQ(u.discont, int(u.frame_number) != previous + 1) << u.frame_number;
      previous = u.frame_number;
    }
  }
  EXPECT_EQ(got, expected);
  const auto passed = std::size_t(std::count(expected.begin(), expected.end(), true));
  EXPECT_LT(passed, std::size_t(kFrames));      // the loss did break chains ...
  EXPECT_GT(passed, std::size_t(kFrames) / 3);  // ... and each key frame mended them
  EXPECT_GT(configs, 20u);
  EXPECT_GE(requests, 1u);
  EXPECT_EQ(r.stats().frames, passed);
  EXPECT_EQ(r.stats().key_requests, requests);
  EXPECT_FALSE(r.waiting_for_key_frame() && complete[kFrames - 1] && expected[kFrames - 1]);
}

TEST(SkelReassembler, AWholeFrameLostBetweenFramesIsSeenByItsNumber) {
  const Sent s = make_stream(5, 1400);
  SkelReassembler r;
  std::vector<int> passed;
  std::size_t requests = 0;
  std::string problem;
  for (std::size_t i = 0; i < s.payloads.size(); ++i) {
    if (s.frame_of[i] == 2)
      continue;  // every packet of frame 2, and nothing else
    // No sequence gap is reported: only the frame numbers show the loss.
    const ReassemblyResult out = r.push(s.payloads[i], s.timestamps[i], false);
    requests += out.request_key_frame;
    if (!out.problem.empty())
      problem = out.problem;
    for (const SkelUnit& u : out.units)
      if (!u.config)
        passed.push_back(u.frame_number);
  }
  EXPECT_EQ(passed, (std::vector<int>{0, 1}));
  EXPECT_EQ(requests, 1u);
  EXPECT_EQ(problem, "frame 4 waits for a key frame");
  EXPECT_EQ(r.stats().lost_frames, 1u);
  EXPECT_TRUE(r.waiting_for_key_frame());
}

TEST(SkelReassembler, AKeyFrameAfterALostFrameAsksForNothing) {
  const Sent s = make_stream(12, 1400);
  SkelReassembler r;
  std::size_t requests = 0;
  std::vector<int> passed;
  for (std::size_t i = 0; i < s.payloads.size(); ++i) {
    if (s.frame_of[i] == 9)
      continue;  // the whole of frame 9, the last before the key frame 10
    const ReassemblyResult out = r.push(s.payloads[i], s.timestamps[i], false);
    requests += out.request_key_frame;
    for (const SkelUnit& u : out.units)
      if (!u.config)
        passed.push_back(u.frame_number);
  }
  EXPECT_EQ(passed, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11}));
  EXPECT_EQ(requests, 0u);
  EXPECT_EQ(r.stats().lost_frames, 1u);
  EXPECT_FALSE(r.waiting_for_key_frame());
}

TEST(SkelReassembler, AsksAgainEveryThirdOfASecondAndConfigsPassWhileWaiting) {
  SkelReassembler r;
  const Bytes delta = random_bytes(3000, 9), config = random_bytes(200, 10);
  std::size_t requests = 0, configs = 0;
  // 40 delta frames at 15 frames/s and a config unit with each: no key frame comes.
  for (int f = 0; f < 40; ++f) {
    const std::uint32_t ts = 0xffff0000u + std::uint32_t(f) * 6000;  // wraps around
    for (const Bytes& p : packets(config, false, true, std::uint16_t(f), 1400)) {
      const ReassemblyResult out = r.push(p, ts, false);
      configs += out.units.size();
    }
    for (const Bytes& p : packets(delta, false, false, std::uint16_t(f), 1400)) {
      const ReassemblyResult out = r.push(p, ts, false);
      EXPECT_TRUE(out.units.empty());
      requests += out.request_key_frame;
    }
  }
  EXPECT_EQ(configs, 40u);
  EXPECT_TRUE(r.waiting_for_key_frame());
  // Frames 0, 5, 10, ..., 35: at once, then each 30,000 ticks.
  EXPECT_EQ(requests, 8u);
  // A key frame ends the wait.
  const Bytes key = random_bytes(4000, 11);
  std::size_t passed = 0;
  for (const Bytes& p : packets(key, true, false, 40, 1400))
    passed += r.push(p, 0xffff0000u + 40 * 6000, false).units.size();
  EXPECT_EQ(passed, 1u);
  EXPECT_FALSE(r.waiting_for_key_frame());
}

TEST(SkelReassembler, AMalformedOrStrayPacketDropsThePartialFrame) {
  const Bytes key = random_bytes(4000, 12);
  const std::vector<Bytes> p = packets(key, true, false, 0, 1400);
  ASSERT_GE(p.size(), 3u);
  SkelReassembler r;
  r.push(p[0], 0, false);
  Bytes bad = p[1];
  bad[0] |= 0xc0;  // header version 3
  ReassemblyResult out = r.push(bad, 0, false);
  EXPECT_TRUE(out.malformed);
  EXPECT_EQ(out.dropped, 1u);
  EXPECT_NE(out.problem.find("version"), std::string::npos) << out.problem;
  EXPECT_TRUE(out.request_key_frame);
  out = r.push(p[2], 0, false);  // the rest has no start
  EXPECT_TRUE(out.units.empty());
  EXPECT_EQ(r.stats().malformed, 1u);
  // A fragment that does not follow on where the unit ended drops it too.
  r.reset();
  r.push(p[0], 0, false);
  out = r.push(p[2], 0, false);
  EXPECT_EQ(out.dropped, 2u);  // the partial frame, and the stray fragment
  for (const Bytes& q : p)
    out = r.push(q, 0, false);
  ASSERT_EQ(out.units.size(), 1u);
  EXPECT_EQ(out.units[0].bytes, key);
}

}  // namespace
