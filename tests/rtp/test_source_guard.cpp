// lib/rtp/source_guard: which packets a site receiver lets in. One sender at a time, taken after
// its probation; another only once the first has gone silent; floods of SSRCs, garbage and
// retransmissions of nothing dropped and counted; the RTP header's lengths checked.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "core/error.h"
#include "core/rate_limit.h"
#include "rtp/rtcp_guard.h"
#include "rtp/skel_rtp.h"
#include "rtp/source_guard.h"

using namespace ti::rtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

// An RTP packet of payload type `pt` with an X-TI-SKEL payload (a whole one-fragment unit).
Bytes packet(std::uint32_t ssrc, std::uint16_t seq, std::uint8_t pt = 96, std::uint32_t ts = 0) {
  Bytes b(kRtpHeaderBytes + kSkelPayloadHeaderBytes + 4, 0);
  b[0] = 0x80;
  b[1] = pt;
  b[2] = std::uint8_t(seq >> 8);
  b[3] = std::uint8_t(seq);
  for (int i = 0; i < 4; ++i)
    b[4 + i] = std::uint8_t(ts >> (24 - 8 * i));
  for (int i = 0; i < 4; ++i)
    b[8 + i] = std::uint8_t(ssrc >> (24 - 8 * i));
  write_payload_header({false, false, true, true, seq, 0},
                       std::span(b).subspan(kRtpHeaderBytes, kSkelPayloadHeaderBytes));
  return b;
}

// A retransmission (RFC 4588) of packet `original`: its sequence number, then its payload.
Bytes repair(std::uint32_t ssrc, std::uint16_t seq, std::uint16_t original) {
  Bytes b = packet(ssrc, seq, 97);
  b.insert(b.begin() + kRtpHeaderBytes, {std::uint8_t(original >> 8), std::uint8_t(original)});
  return b;
}

GuardSettings with_repairs() {
  GuardSettings s;
  s.rtx_payload_type = 97;
  return s;
}

// Passes now (neither dropped nor held).
bool passes(SourceGuard& g, const Bytes& p, std::uint64_t now) {
  const GuardVerdict v = g.push(p, now);
  return !v.drop && !v.held;
}

}  // namespace

TEST(RtpHeader, LengthsThatDoNotHoldAreRefused) {
  std::string problem;
  Bytes p = packet(1, 1);
  ASSERT_TRUE(parse_rtp_packet(p, problem));
  EXPECT_EQ(parse_rtp_packet(p, problem)->payload.size(), kSkelPayloadHeaderBytes + 4);
  EXPECT_FALSE(parse_rtp_packet(std::span(p).first(11), problem));
  Bytes v1 = p;
  v1[0] = 0x40;
  EXPECT_FALSE(parse_rtp_packet(v1, problem));
  EXPECT_EQ(problem, "not RTP version 2");
  Bytes csrc = p;
  csrc[0] = 0x8f;  // 15 CSRCs: 60 bytes that are not there
  EXPECT_FALSE(parse_rtp_packet(csrc, problem));
  Bytes ext = p;
  ext[0] = 0x90;
  ext[14] = 0xff;  // an extension of 65535 words
  EXPECT_FALSE(parse_rtp_packet(ext, problem));
  Bytes pad = p;
  pad[0] = 0xa0;
  pad.back() = 200;
  EXPECT_FALSE(parse_rtp_packet(pad, problem));
  pad.back() = 4;  // the last four bytes are padding
  ASSERT_TRUE(parse_rtp_packet(pad, problem));
  EXPECT_EQ(parse_rtp_packet(pad, problem)->payload.size(), kSkelPayloadHeaderBytes);
}

TEST(SourceGuard, TakesTheFirstSenderAfterItsProbation) {
  SourceGuard g;
  HeldPackets<int> held(64, 2);
  for (int seq : {100, 101}) {
    const GuardVerdict v = g.push(packet(7, std::uint16_t(seq)), std::uint64_t(seq) * kMs);
    EXPECT_FALSE(v.drop);
    ASSERT_TRUE(v.held);
    EXPECT_EQ(v.first_held, seq == 100);
    held.hold(7, v.first_held, seq);
  }
  const GuardVerdict third = g.push(packet(7, 102), 102 * kMs);
  EXPECT_FALSE(third.drop);
  EXPECT_FALSE(third.held);
  EXPECT_TRUE(third.new_sender);
  EXPECT_EQ(held.release(7), (std::vector<int>{100, 101}));  // then 102: nothing lost
  EXPECT_TRUE(passes(g, packet(7, 103), 103 * kMs));
  EXPECT_EQ(g.stats().senders, 1u);
  EXPECT_EQ(g.stats().sender_ssrc, 7u);
  EXPECT_EQ(g.stats().passed, 4u);
  EXPECT_EQ(g.stats().probation, 2u);
  for (std::uint64_t n : g.stats().dropped)
    EXPECT_EQ(n, 0u);
}

TEST(SourceGuard, ProbationNeedsPacketsInSequence) {
  SourceGuard g;
  for (std::uint16_t s : {10, 12, 14, 16, 18}) {
    const GuardVerdict v = g.push(packet(7, s), s * kMs);
    EXPECT_TRUE(v.held);
    EXPECT_TRUE(v.first_held);  // each one starts the run again
  }
  EXPECT_EQ(g.stats().senders, 0u);
}

TEST(SourceGuard, AnotherSenderWaitsUntilTheCurrentOneIsSilent) {
  SourceGuard g;
  std::uint64_t now = 0;
  std::uint16_t seq = 0;
  for (; seq < 3; ++seq)
    passes(g, packet(1, seq), now += kMs);
  // A second sender, interleaved with the first: nothing of it passes, however long it sends.
  std::uint16_t other = 5000;
  for (int i = 0; i < 100; ++i) {
    EXPECT_TRUE(passes(g, packet(1, seq++), now += 10 * kMs));
    EXPECT_FALSE(passes(g, packet(2, other++), now += kMs));
  }
  // The first one stops (site A restarted): after the timeout the new one is taken.
  now += 400 * kMs;
  EXPECT_FALSE(passes(g, packet(2, other++), now));
  now += 200 * kMs;
  EXPECT_FALSE(passes(g, packet(2, other++), now));
  EXPECT_FALSE(passes(g, packet(2, other++), now += kMs));
  EXPECT_TRUE(passes(g, packet(2, other++), now += kMs));
  EXPECT_EQ(g.stats().sender_ssrc, 2u);
  EXPECT_EQ(g.stats().senders, 2u);
  // and the old one, coming back, is now the other sender.
  EXPECT_FALSE(passes(g, packet(1, seq++), now += kMs));
}

TEST(SourceGuard, AFloodOfNewSsrcsNeitherGetsInNorKeepsARealSenderOut) {
  SourceGuard g;
  std::mt19937 rng(3);
  std::uint64_t now = 0;
  std::uint16_t seq = 40000;
  // 2000 one-packet SSRCs a second, a real sender at 200 packets a second among them.
  for (int i = 0; i < 4000; ++i) {
    now += kMs / 2;
    passes(g, packet(std::uint32_t(rng()), std::uint16_t(rng())), now);
    if (i % 10 == 9)
      passes(g, packet(0xabc, seq++, 96, std::uint32_t(now / 1000 * 90 / 1000)), now);
  }
  EXPECT_EQ(g.stats().senders, 1u);
  EXPECT_EQ(g.stats().sender_ssrc, 0xabcu);
  EXPECT_EQ(g.stats().passed, 400u);  // its probation's two held, then passed
}

TEST(SourceGuard, ASilentSenderIsTakenAgainByProbation) {
  SourceGuard g;
  std::uint64_t now = 0;
  std::uint16_t seq = 0;
  for (int i = 0; i < 3; ++i)
    g.push(packet(1, seq++), now += 10 * kMs);
  EXPECT_TRUE(passes(g, packet(1, seq++), now += 10 * kMs));
  // Silent for the timeout: it comes back as any SSRC would, held through its probation.
  now += 600 * kMs;
  EXPECT_TRUE(g.push(packet(1, seq++), now).held);
  EXPECT_TRUE(g.push(packet(1, seq++), now += kMs).held);
  EXPECT_TRUE(g.push(packet(1, seq++), now += kMs).new_sender);
  EXPECT_EQ(g.stats().senders, 2u);
}

TEST(SourceGuard, GarbageAndOtherPayloadTypesAreDroppedByKind) {
  SourceGuard g;
  std::mt19937 rng(5);
  for (int i = 0; i < 1000; ++i) {
    Bytes b(std::size_t(rng() % 1500));
    for (auto& v : b)
      v = std::uint8_t(rng());
    EXPECT_FALSE(passes(g, b, std::uint64_t(i) * kMs));
  }
  EXPECT_FALSE(passes(g, packet(1, 1, 33), 0));
  Bytes bad = packet(1, 1);
  bad[kRtpHeaderBytes] = 0xff;  // another payload header version
  EXPECT_EQ(g.push(bad, 0).drop, GuardDrop::kMalformedPayload);
  EXPECT_EQ(g.stats().senders, 0u);
  EXPECT_EQ(g.stats().passed, 0u);
  std::uint64_t total = 0;
  for (std::uint64_t n : g.stats().dropped)
    total += n;
  EXPECT_EQ(total + g.stats().probation, g.stats().packets);
  EXPECT_GT(g.stats().dropped[std::size_t(GuardDrop::kNotRtp)], 0u);
}

TEST(SourceGuard, RetransmissionsPassOnlyForPacketsKnownMissing) {
  SourceGuard g(with_repairs());
  std::uint64_t now = 0;
  for (std::uint16_t s = 0; s < 3; ++s)
    passes(g, packet(1, s), now += kMs);
  EXPECT_EQ(g.push(repair(9, 0, 1), now).drop, GuardDrop::kUnrequestedRepair);
  passes(g, packet(1, 6), now += kMs);  // 3, 4 and 5 lost
  EXPECT_TRUE(passes(g, repair(9, 1, 4), now += kMs));
  EXPECT_FALSE(passes(g, repair(9, 2, 4), now += kMs));  // repaired already
  EXPECT_TRUE(passes(g, packet(1, 3), now += kMs));      // late, not lost
  EXPECT_FALSE(passes(g, repair(9, 3, 3), now += kMs));
  EXPECT_TRUE(passes(g, repair(9, 4, 5), now += kMs));
  EXPECT_EQ(g.stats().repairs, 2u);
  // Too late to be of use: the loss is forgotten.
  passes(g, packet(1, 8), now += kMs);
  EXPECT_FALSE(passes(g, repair(9, 5, 7), now += 3000 * kMs));
  // Without a retransmission payload type, 97 is just another payload type.
  SourceGuard plain;
  EXPECT_EQ(plain.push(repair(9, 0, 1), 0).drop, GuardDrop::kPayloadType);
}

TEST(HeldPackets, KeepsTheCurrentRunOfBoundedlyManySources) {
  HeldPackets<int> held(2, 2);
  held.hold(1, true, 10);
  held.hold(1, false, 11);
  held.hold(1, false, 12);  // beyond the probation's length: not kept
  held.hold(2, true, 20);
  held.hold(2, true, 21);  // a new run
  held.hold(3, true, 30);  // room for two sources: 1 is forgotten
  EXPECT_EQ(held.size(), 2u);
  EXPECT_TRUE(held.release(1).empty());
  held.hold(2, true, 22);
  held.hold(3, true, 31);
  EXPECT_EQ(held.release(2), std::vector<int>{22});
  EXPECT_EQ(held.size(), 0u);  // release forgets the others
}

TEST(SourceGuard, RefusesSettingsThatLetNothingIn) {
  GuardSettings s;
  s.probation = 0;
  EXPECT_THROW(SourceGuard{s}, ti::core::Error);
  s = {};
  s.max_candidates = 0;
  EXPECT_THROW(SourceGuard{s}, ti::core::Error);
}

TEST(RateLimiter, ReportsOncePerIntervalPerKindWithTheCountHeldBack) {
  ti::core::RateLimiter<2> limit;
  std::uint64_t n = 0;
  EXPECT_TRUE(limit.event(0, 0, n));
  EXPECT_EQ(n, 1u);
  for (int i = 1; i < 100; ++i)
    EXPECT_FALSE(limit.event(0, std::uint64_t(i) * kMs, n));
  EXPECT_TRUE(limit.event(1, 100 * kMs, n));  // another kind has its own second
  EXPECT_EQ(n, 1u);
  EXPECT_TRUE(limit.event(0, 1000 * kMs, n));
  EXPECT_EQ(n, 100u);
}

namespace {

// A compound RTCP packet: a sender report of `ssrc`, then an SDES chunk header's worth.
Bytes report(std::uint32_t ssrc) {
  Bytes b(28 + 8, 0);
  b[0] = 0x80;
  b[1] = 200;
  b[3] = 6;  // 7 words
  for (int i = 0; i < 4; ++i)
    b[4 + i] = std::uint8_t(ssrc >> (24 - 8 * i));
  b[28] = 0x81;
  b[29] = 202;
  b[31] = 1;  // 2 words
  return b;
}

}  // namespace

TEST(RtcpGuard, LetsInBoundedlyManyReportingSendersAndNoFlood) {
  ti::rtp::RtcpGuard g;
  std::string problem;
  const std::uint64_t s = 1'000'000'000;
  EXPECT_FALSE(g.push(report(1), 0, problem));  // its probation
  EXPECT_TRUE(g.push(report(1), 1 * s, problem));
  // 10,000 one-report SSRCs: none gets in, and the sender's reports still pass.
  std::mt19937 rng(7);
  for (int i = 0; i < 10000; ++i)
    EXPECT_FALSE(g.push(report(std::uint32_t(rng()) | 0x100), 2 * s + std::uint64_t(i), problem));
  EXPECT_TRUE(g.push(report(1), 3 * s, problem));
  EXPECT_EQ(g.stats().sources, 1u);
  // A restarted sender reports under a new SSRC: in after its probation.
  EXPECT_FALSE(g.push(report(2), 4 * s, problem));
  EXPECT_TRUE(g.push(report(2), 5 * s, problem));
  // At most four at once; one silent for the window makes room.
  for (std::uint32_t ssrc : {3u, 4u, 5u})
    for (int k = 0; k < 2; ++k)
      g.push(report(ssrc), 6 * s + std::uint64_t(k), problem);
  EXPECT_EQ(g.stats().sources, 4u);
  EXPECT_FALSE(g.push(report(5), 7 * s, problem));
  EXPECT_TRUE(g.push(report(5), 35 * s, problem));  // 1 and 2 silent for 30 s make room
  // Not compound RTCP: an RTP packet, a bad length, another first type.
  EXPECT_FALSE(g.push(packet(1, 1), 37 * s, problem));
  Bytes bad = report(1);
  bad[3] = 60;
  EXPECT_FALSE(g.push(bad, 37 * s, problem));
  EXPECT_NE(problem.find("runs past"), std::string::npos) << problem;
  bad = report(1);
  bad[1] = 206;
  EXPECT_FALSE(g.push(bad, 37 * s, problem));
  EXPECT_EQ(g.stats().malformed, 3u);
}
