// lib/rtp: the X-TI-SKEL payload header, fragmentation for MTUs from 200 to 9000 bytes and frames
// from 1 byte to 500 KB, the receiver's rules under loss, and the sender's pacing
// (docs/rtp-payload.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "rtp/pacing.h"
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

TEST(SkelReassembler, AUnitLongerThanTheMaximumIsDroppedAndTheNextOnePasses) {
  // A unit that never ends (continuation fragments without an end, as a hostile sender sends).
  SkelReassembler r(10000);
  Bytes fragment(kSkelPayloadHeaderBytes + 1000);
  std::uint32_t offset = 0;
  std::size_t dropped = 0;
  for (int i = 0; i < 50; ++i, offset += 1000) {
    write_payload_header({true, false, i == 0, false, 7, offset}, fragment);
    dropped += r.push(fragment, 0, false).dropped;
  }
  EXPECT_GE(dropped, 1u);
  EXPECT_EQ(r.stats().frames, 0u);
  // A key frame just within the maximum is whole.
  const Bytes key = random_bytes(9000, 4);
  ReassemblyResult out;
  for (const Bytes& q : packets(key, true, false, 8, 1400))
    out = r.push(q, 90, false);
  ASSERT_EQ(out.units.size(), 1u);
  EXPECT_EQ(out.units[0].bytes, key);
  EXPECT_THROW(SkelReassembler(0), ti::core::Error);
  EXPECT_THROW(SkelReassembler(kMaxUnitBytes + 1), ti::core::Error);
}

// The packets of a frame of `bytes` at the default MTU (1400: 1388 bytes of payload a packet).
std::vector<std::size_t> packet_sizes(std::size_t bytes) {
  std::vector<std::size_t> out;
  for (; bytes > 1388; bytes -= 1388)
    out.push_back(1400);
  out.push_back(bytes + 12);
  return out;
}

constexpr std::uint64_t kMs = 1'000'000;

// Every packet once, in order, in groups at rising offsets within the window, at least the
// minimum gap apart.
void expect_valid(const std::vector<PacketGroup>& groups, std::size_t packets,
                  std::uint64_t window_ns) {
  std::size_t next = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    EXPECT_EQ(groups[g].first, next);
    EXPECT_GE(groups[g].count, 1u);
    next += groups[g].count;
    if (g == 0) {
      EXPECT_EQ(groups[g].offset_ns, 0u);
    } else {
      EXPECT_GE(groups[g].offset_ns, groups[g - 1].offset_ns + kMinPacingGapNs);
      EXPECT_LT(groups[g].offset_ns, window_ns);
    }
  }
  EXPECT_EQ(next, packets);
}

TEST(Pacing, AKeyFrameIsSpreadOverTheWindowInEvenGroups) {
  // A 385 kB key frame over half a frame at 15 frames/s: 33 ms allow 33 groups a millisecond
  // apart, of 11.7 kB each; that is less than the least burst, so 23 groups of 16.7 kB.
  const std::vector<std::size_t> sizes = packet_sizes(385'000);
  ASSERT_EQ(sizes.size(), 278u);
  const std::uint64_t window = 33'333'333;
  const std::vector<PacketGroup> groups = plan_pacing(sizes, window);
  expect_valid(groups, sizes.size(), window);
  ASSERT_EQ(groups.size(), 23u);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    EXPECT_EQ(groups[g].offset_ns, g * window / 23) << g;
    EXPECT_GE(groups[g].count, 12u);
    EXPECT_LE(groups[g].count, 13u);
  }
  // With smaller bursts allowed, the gap bounds the count: 33 groups of 8 or 9 packets.
  const std::vector<PacketGroup> fine = plan_pacing(sizes, window, kMinPacingGapNs, 1);
  expect_valid(fine, sizes.size(), window);
  EXPECT_EQ(fine.size(), 33u);
  // And at most a packet a group.
  EXPECT_EQ(plan_pacing(sizes, 10'000 * kMs, kMinPacingGapNs, 1).size(), sizes.size());
}

TEST(Pacing, SmallFramesShortWindowsAndHugePacketsAreSentAtOnceOrAsTheyFit) {
  EXPECT_TRUE(plan_pacing({}, 33 * kMs).empty());
  // A delta frame of 15 kB (11 packets) is smaller than the least burst: at once.
  EXPECT_EQ(plan_pacing(packet_sizes(15'000), 33 * kMs), (std::vector<PacketGroup>{{0, 11, 0}}));
  // A window shorter than the least gap: at once, whatever the size.
  EXPECT_EQ(plan_pacing(packet_sizes(385'000), kMinPacingGapNs - 1),
            (std::vector<PacketGroup>{{0, 278, 0}}));
  EXPECT_EQ(plan_pacing(packet_sizes(385'000), 0), (std::vector<PacketGroup>{{0, 278, 0}}));
  // A packet larger than a group's share (an MTU of 64 kB): the second of three shares begins
  // inside it, so that group stays empty and is skipped.
  const std::vector<std::size_t> jumbo = {1'000, 60'000, 1'000};
  EXPECT_EQ(plan_pacing(jumbo, 10 * kMs), (std::vector<PacketGroup>{{0, 2, 0}, {2, 1, 6'666'666}}));
  // Groups hold whole packets: a group begins with the packet whose first byte lies in its share
  // of the bytes (here two shares: 21 kB each).
  const std::vector<std::size_t> uneven = {20'000, 1'000, 1'000, 20'000};
  EXPECT_EQ(plan_pacing(uneven, 10 * kMs), (std::vector<PacketGroup>{{0, 2, 0}, {2, 2, 5 * kMs}}));
}

TEST(Pacing, ASenderThatFellBehindSpreadsTheRestOverWhatIsLeft) {
  const std::vector<std::size_t> key = packet_sizes(385'000);
  const std::vector<PacketGroup> whole = plan_pacing(key, 33 * kMs);
  // Woken 6 ms late for group 3 (due at 4.3 ms): its packets and the rest over the 22.7 ms left,
  // from now.
  const std::uint64_t now = whole[3].offset_ns + 6 * kMs;
  const std::vector<PacketGroup> rest = plan_rest(key, whole[3].first, now, 33 * kMs);
  const std::vector<std::size_t> tail(key.begin() + std::ptrdiff_t(whole[3].first), key.end());
  std::vector<PacketGroup> expected = plan_pacing(tail, 33 * kMs - now);
  for (PacketGroup& g : expected)
    g.first += whole[3].first;
  EXPECT_EQ(rest, expected);
  ASSERT_GT(rest.size(), 10u);
  EXPECT_EQ(rest.front().first, whole[3].first);
  EXPECT_EQ(rest.back().first + rest.back().count, key.size());
  // Past the window's end: the rest at once; past the last packet: nothing.
  EXPECT_EQ(plan_rest(key, 100, 40 * kMs, 33 * kMs),
            (std::vector<PacketGroup>{{100, key.size() - 100, 0}}));
  EXPECT_TRUE(plan_rest(key, key.size(), 0, 33 * kMs).empty());
}

TEST(Pacing, AnEarlyFrameWaitsForItsTimeAndALateOneIsCompressedWithoutCarryingDelay) {
  const std::vector<std::size_t> key = packet_sizes(385'000);
  const std::uint64_t window = 33 * kMs, frame = 66 * kMs, t0 = 1000 * kMs;
  FramePacer pacer;
  // Early (a sink that syncs holds it until then anyway): from when it is due.
  FramePacer::Plan p = pacer.plan(key, t0, t0 - 5 * kMs, window);
  EXPECT_EQ(p.start_ns, t0);
  EXPECT_EQ(p.end_ns, t0 + window);
  EXPECT_FALSE(p.compressed);
  EXPECT_EQ(p.groups, plan_pacing(key, window));
  // 10 ms late after an early frame: the 23 ms left of its window.
  p = pacer.plan(key, t0 + frame, t0 + frame + 10 * kMs, window);
  EXPECT_EQ(p.start_ns, t0 + frame + 10 * kMs);
  EXPECT_EQ(p.end_ns, t0 + frame + window);
  EXPECT_TRUE(p.compressed);
  EXPECT_FALSE(p.late);
  EXPECT_EQ(p.groups, plan_pacing(key, window - 10 * kMs));
  // Later than its whole window: at once, and the next frame on time keeps its whole window.
  p = pacer.plan(key, t0 + 2 * frame, t0 + 2 * frame + 40 * kMs, window);
  EXPECT_TRUE(p.late);
  EXPECT_EQ(p.groups.size(), 1u);
  p = pacer.plan(key, t0 + 3 * frame, t0 + 3 * frame, window);
  EXPECT_EQ(p.start_ns, t0 + 3 * frame);
  EXPECT_FALSE(p.compressed);
  EXPECT_EQ(p.groups.size(), 23u);
}

TEST(Pacing, FramesThatAlwaysComeLateArePacedFromWhenTheyUsuallyCome) {
  // Sinks that do not sync: every frame reaches the payloader 50 ms after its running time
  // (the time the pipeline took), give or take 3 ms.
  const std::vector<std::size_t> key = packet_sizes(385'000);
  const std::uint64_t window = 33 * kMs, frame = 66 * kMs;
  FramePacer pacer;
  const std::uint64_t late[] = {53, 50, 47, 52, 50};
  std::vector<FramePacer::Plan> plans;
  for (std::size_t k = 0; k < std::size(late); ++k)
    plans.push_back(pacer.plan(key, k * frame, k * frame + late[k] * kMs, window));
  // The first three, each earlier than any before it, from when they came; the fourth, 5 ms
  // later than the earliest, is compressed by those 5 ms; the fifth by 3 ms.
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(plans[k].start_ns, k * frame + late[k] * kMs) << k;
    EXPECT_FALSE(plans[k].compressed) << k;
    EXPECT_EQ(plans[k].groups.size(), 23u) << k;
  }
  EXPECT_TRUE(plans[3].compressed);
  EXPECT_EQ(plans[3].groups, plan_pacing(key, window - 5 * kMs));
  EXPECT_EQ(plans[4].groups, plan_pacing(key, window - 3 * kMs));
  // A frame 400 ms late (a stall upstream) is sent at once and does not move the floor: the
  // next, at 50 ms again, is paced whole from its usual time.
  EXPECT_TRUE(pacer.plan(key, 5 * frame, 5 * frame + 400 * kMs, window).late);
  const FramePacer::Plan after = pacer.plan(key, 6 * frame, 6 * frame + 47 * kMs, window);
  EXPECT_FALSE(after.compressed);
  EXPECT_EQ(after.start_ns, 6 * frame + 47 * kMs);
  // The floor is the least of the last frames only: after 32 frames at 60 ms, 60 ms is on time.
  for (std::size_t k = 7; k < 7 + FramePacer::kLatenessFrames; ++k)
    pacer.plan(key, k * frame, k * frame + 60 * kMs, window);
  const std::uint64_t k = 7 + FramePacer::kLatenessFrames;
  EXPECT_FALSE(pacer.plan(key, k * frame, k * frame + 60 * kMs, window).compressed);
  // A reset forgets the floor: the same frame is then on time too.
  pacer.reset();
  EXPECT_FALSE(pacer.plan(key, (k + 1) * frame, (k + 1) * frame + 90 * kMs, window).compressed);
}

}  // namespace
