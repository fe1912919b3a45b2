// SRTP and SRTCP over libsrtp: what passes, what is dropped and why, and the key roll-over.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/error.h"
#include "secure/srtp_session.h"

namespace ti::secure {
namespace {

constexpr SrtpSuite kSuite = SrtpSuite::aes_cm_128_hmac_sha1_80;
constexpr std::uint64_t kMs = 1'000'000;

// An RTP packet of payload type 96 whose payload is a recognisable text.
std::vector<std::uint8_t> rtp_packet(std::uint32_t ssrc, std::uint16_t seq) {
  std::vector<std::uint8_t> p = {0x80,
                                 96,
                                 std::uint8_t(seq >> 8),
                                 std::uint8_t(seq),
                                 0,
                                 0,
                                 0,
                                 1,
                                 std::uint8_t(ssrc >> 24),
                                 std::uint8_t(ssrc >> 16),
                                 std::uint8_t(ssrc >> 8),
                                 std::uint8_t(ssrc)};
  const std::string text = "TISK key frame payload " + std::to_string(seq);
  p.insert(p.end(), text.begin(), text.end());
  return p;
}

// A receiver report without report blocks.
std::vector<std::uint8_t> rtcp_packet(std::uint32_t ssrc) {
  return {0x80,
          201,
          0,
          1,
          std::uint8_t(ssrc >> 24),
          std::uint8_t(ssrc >> 16),
          std::uint8_t(ssrc >> 8),
          std::uint8_t(ssrc)};
}

std::vector<std::uint8_t> protect(SrtpSender& s, std::vector<std::uint8_t> p) {
  const std::size_t n = p.size();
  p.resize(n + kSrtpMaxOverhead);
  p.resize(s.protect(p.data(), n));
  return p;
}

// The verdict on a copy of `p`; `out` gets the bytes that passed.
SrtpVerdict receive(SrtpReceiver& r, std::vector<std::uint8_t> p, std::uint64_t now_ns,
                    std::vector<std::uint8_t>* out = nullptr) {
  const SrtpVerdict v = r.unprotect(p, now_ns);
  if (out && !v.drop)
    *out = std::vector<std::uint8_t>(p.begin(), p.begin() + std::ptrdiff_t(v.size));
  return v;
}

bool contains(const std::vector<std::uint8_t>& hay, const std::string& needle) {
  return std::search(hay.begin(), hay.end(), needle.begin(), needle.end()) != hay.end();
}

TEST(Srtp, EveryPacketIsEncryptedAndAuthenticated) {
  const MasterKey key = random_key(kSuite);
  SrtpSender sender(kSuite, key);
  SrtpReceiver receiver(kSuite, key);
  for (std::uint16_t seq = 65530; seq != 10; ++seq) {  // across the sequence numbers' wrap
    const std::vector<std::uint8_t> plain = rtp_packet(1234, seq);
    const std::vector<std::uint8_t> wire = protect(sender, plain);
    EXPECT_EQ(wire.size(), plain.size() + 10);  // the 80-bit tag
    EXPECT_FALSE(contains(wire, "TISK"));
    std::vector<std::uint8_t> back;
    const SrtpVerdict v = receive(receiver, wire, 0, &back);
    ASSERT_FALSE(v.drop) << drop_name(*v.drop);
    EXPECT_EQ(back, plain);
    EXPECT_EQ(v.ssrc, 1234u);
    EXPECT_EQ(v.new_sender, seq == 65530);
  }
  const std::vector<std::uint8_t> report = rtcp_packet(99);
  const std::vector<std::uint8_t> wire = protect(sender, report);
  EXPECT_EQ(wire.size(), report.size() + 4 + 10);  // the SRTCP index and the tag
  std::vector<std::uint8_t> back;
  const SrtpVerdict v = receive(receiver, wire, 0, &back);
  ASSERT_FALSE(v.drop);
  EXPECT_TRUE(v.rtcp);
  EXPECT_EQ(back, report);
  EXPECT_EQ(receiver.stats().passed, 17u);
  EXPECT_EQ(receiver.stats().senders, 2u);
}

TEST(Srtp, EverySuiteRoundTrips) {
  for (std::size_t i = 0; i < kSrtpSuites; ++i) {
    const auto suite = SrtpSuite(i);
    const MasterKey key = random_key(suite);
    SrtpSender sender(suite, key);
    SrtpReceiver receiver(suite, key);
    const std::vector<std::uint8_t> plain = rtp_packet(7, 1);
    std::vector<std::uint8_t> back;
    EXPECT_FALSE(receive(receiver, protect(sender, plain), 0, &back).drop) << suite_name(suite);
    EXPECT_EQ(back, plain) << suite_name(suite);
    EXPECT_FALSE(receive(receiver, protect(sender, rtcp_packet(8)), 0).drop) << suite_name(suite);
  }
}

TEST(Srtp, AKeyOfTheWrongLengthIsRefused) {
  try {
    SrtpSender s(SrtpSuite::aead_aes_128_gcm, random_key(kSuite));
    ADD_FAILURE() << "a 30-byte key taken for AES-128-GCM";
  } catch (const core::Error& e) {
    EXPECT_STREQ(e.what(), "AEAD_AES_128_GCM needs a key of 28 bytes, not 30");
  }
}

TEST(Srtp, PacketsWithoutTheKeyAreDroppedAndCounted) {
  const MasterKey key = random_key(kSuite);
  SrtpSender sender(kSuite, key);
  SrtpSender stranger(kSuite, random_key(kSuite));
  SrtpReceiver receiver(kSuite, key);
  // A stranger's SSRC, never authenticated: an unknown sender.
  EXPECT_EQ(receive(receiver, protect(stranger, rtp_packet(555, 1)), 0).drop,
            SrtpDrop::unknown_sender);
  // Clear RTP, as a sender without SRTP sends it.
  EXPECT_EQ(receive(receiver, rtp_packet(556, 1), 0).drop, SrtpDrop::unknown_sender);
  // Under the real sender's SSRC once it has authenticated: forged.
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1234, 1)), 0).drop);
  EXPECT_EQ(receive(receiver, protect(stranger, rtp_packet(1234, 2)), 0).drop, SrtpDrop::forged);
  std::vector<std::uint8_t> tampered = protect(sender, rtp_packet(1234, 3));
  tampered[14] ^= 1;
  EXPECT_EQ(receive(receiver, tampered, 0).drop, SrtpDrop::forged);
  EXPECT_EQ(receive(receiver, protect(stranger, rtcp_packet(1234)), 0).drop, SrtpDrop::forged);
  EXPECT_EQ(receive(receiver, {0x80, 96, 0}, 0).drop, SrtpDrop::malformed);
  EXPECT_EQ(receive(receiver, std::vector<std::uint8_t>(40, 0), 0).drop, SrtpDrop::malformed);
  const SrtpReceiverStats& s = receiver.stats();
  EXPECT_EQ(s.packets, 8u);
  EXPECT_EQ(s.passed, 1u);
  EXPECT_EQ(s.dropped[std::size_t(SrtpDrop::unknown_sender)], 2u);
  EXPECT_EQ(s.dropped[std::size_t(SrtpDrop::forged)], 3u);
  EXPECT_EQ(s.dropped[std::size_t(SrtpDrop::malformed)], 2u);
  EXPECT_EQ(s.senders, 1u);
}

TEST(Srtp, ReplaysAreDropped) {
  const MasterKey key = random_key(kSuite);
  SrtpSender sender(kSuite, key);
  SrtpReceiver receiver(kSuite, key, SrtpReceiver::kDefaultGraceNs, 128);
  std::vector<std::vector<std::uint8_t>> sent;
  for (std::uint16_t seq = 0; seq < 300; ++seq) {
    sent.push_back(protect(sender, rtp_packet(42, seq)));
    EXPECT_FALSE(receive(receiver, sent.back(), 0).drop);
  }
  EXPECT_EQ(receive(receiver, sent[299], 0).drop, SrtpDrop::replayed);  // in the window
  EXPECT_EQ(receive(receiver, sent[10], 0).drop, SrtpDrop::replayed);   // older than it
  const std::vector<std::uint8_t> report = protect(sender, rtcp_packet(42));
  EXPECT_FALSE(receive(receiver, report, 0).drop);
  EXPECT_EQ(receive(receiver, report, 0).drop, SrtpDrop::replayed);
  EXPECT_EQ(receiver.stats().dropped[std::size_t(SrtpDrop::replayed)], 3u);
}

TEST(Srtp, ARolloverLosesNoPacket) {
  const MasterKey old_key = random_key(kSuite);
  const MasterKey new_key = random_key(kSuite);
  SrtpSender sender(kSuite, old_key);
  SrtpReceiver receiver(kSuite, old_key, 100 * kMs);
  EXPECT_FALSE(receiver.add_key(old_key));  // the same key: nothing to roll over to
  std::uint16_t seq = 0;
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, seq++)), 0).drop);
  EXPECT_TRUE(receiver.add_key(new_key));
  EXPECT_EQ(receiver.stats().keys_accepted, 2u);
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, seq++)), 1 * kMs).drop);
  const std::vector<std::uint8_t> late = protect(sender, rtp_packet(1, seq++));
  sender.rekey(new_key);
  const SrtpVerdict first_new = receive(receiver, protect(sender, rtp_packet(1, seq++)), 2 * kMs);
  EXPECT_FALSE(first_new.drop);
  EXPECT_TRUE(first_new.rollover);
  // A packet under the old key, overtaken on the way, still passes within the grace time ...
  EXPECT_FALSE(receive(receiver, late, 50 * kMs).drop);
  for (int i = 0; i < 5; ++i)
    EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, seq++)), 60 * kMs).drop);
  // ... and no longer after it: the old key is gone.
  SrtpSender old_sender(kSuite, old_key);
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, seq++)), 200 * kMs).drop);
  EXPECT_EQ(receiver.stats().keys_accepted, 1u);
  EXPECT_EQ(receive(receiver, protect(old_sender, rtp_packet(1, seq++)), 201 * kMs).drop,
            SrtpDrop::forged);
  EXPECT_EQ(receiver.stats().rollovers, 1u);
  EXPECT_EQ(receiver.stats().passed, 10u);
}

// A sender's new session under the new key counts its SRTCP index from 0 again: below what the
// old key's session has seen, which must not make its reports replays.
TEST(Srtp, RtcpUnderTheNewKeyIsNoReplayOfTheOldOnes) {
  const MasterKey old_key = random_key(kSuite), new_key = random_key(kSuite);
  SrtpSender sender(kSuite, old_key);
  SrtpReceiver receiver(kSuite, old_key);
  for (int i = 0; i < 5; ++i)
    EXPECT_FALSE(receive(receiver, protect(sender, rtcp_packet(77)), 0).drop);
  receiver.add_key(new_key);
  sender.rekey(new_key);
  for (int i = 0; i < 5; ++i) {
    const SrtpVerdict v = receive(receiver, protect(sender, rtcp_packet(77)), 0);
    EXPECT_FALSE(v.drop) << "report " << i << ": " << drop_name(*v.drop);
    EXPECT_EQ(v.rollover, i == 0);
  }
  EXPECT_EQ(receiver.stats().dropped[std::size_t(SrtpDrop::replayed)], 0u);
}

TEST(Srtp, AThirdKeyReplacesTheOneNotYetUsed) {
  const MasterKey a = random_key(kSuite), b = random_key(kSuite), c = random_key(kSuite);
  SrtpSender sender(kSuite, a);
  SrtpReceiver receiver(kSuite, a);
  EXPECT_TRUE(receiver.add_key(b));
  EXPECT_TRUE(receiver.add_key(c));  // b never used: the sender is still on a
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, 1)), 0).drop);
  sender.rekey(c);
  EXPECT_TRUE(receive(receiver, protect(sender, rtp_packet(1, 2)), 0).rollover);
  SrtpSender with_b(kSuite, b);
  EXPECT_EQ(receive(receiver, protect(with_b, rtp_packet(1, 3)), 0).drop, SrtpDrop::forged);
}

TEST(Srtp, AKeyIsUsedOnce) {
  const MasterKey a = random_key(kSuite), b = random_key(kSuite);
  SrtpSender sender(kSuite, a);
  sender.rekey(a);  // the key in use: nothing changes
  EXPECT_EQ(sender.rekeys(), 0u);
  sender.rekey(b);
  EXPECT_THROW(sender.rekey(a), core::Error);  // back to a: its keystream again
  SrtpReceiver receiver(kSuite, a, 0);
  EXPECT_TRUE(receiver.add_key(b));
  EXPECT_THROW(receiver.add_key(a), core::Error);  // going back while b waits
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, 1)), 0).drop);  // b in use
  EXPECT_FALSE(receive(receiver, protect(sender, rtp_packet(1, 2)), 1).drop);  // a retired
  EXPECT_THROW(receiver.add_key(a), core::Error);  // replays of what a protected
}

TEST(Srtp, TheSenderRefusesWhatIsNotRtp) {
  SrtpSender sender(kSuite, random_key(kSuite));
  std::vector<std::uint8_t> p(40 + kSrtpMaxOverhead, 0);
  EXPECT_THROW(sender.protect(p.data(), 40), core::Error);  // version 0
  EXPECT_THROW(sender.protect(p.data(), 5), core::Error);
  std::vector<std::uint8_t> twice = rtp_packet(3, 9);
  protect(sender, twice);
  EXPECT_THROW(protect(sender, twice), core::Error);  // a sequence number sent twice
}

}  // namespace
}  // namespace ti::secure
