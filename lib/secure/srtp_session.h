// SRTP and SRTCP (RFC 3711; AES-GCM, RFC 7714) for a site link, over libsrtp: a sender that
// protects every packet, a receiver that lets through only packets that authenticate and are not
// replays, counting the rest by kind, and the roll-over from one key to the next without losing
// a packet (docs/security.md).
//
// Both sides share one master key for every SSRC in both directions (RFC 3711 section 9.1: the
// SSRCs differ, so no keystream is used twice). An RTP and an RTCP packet are told apart by the
// second byte (RFC 5761), so one sender or receiver serves either stream, or both on one port.
//
// Key roll-over: the receiver accepts a second key beside the one in use (add_key) at once; the
// sender starts using a new key (rekey) some seconds later, once every receiver has it. When the
// first packet authenticates under the new key, the old one is kept `key_grace_ns` longer for
// packets still on the way (retransmissions, reordering), then forgotten.
//
// Thread-safety: none; one user at a time (an element's streaming thread).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "secure/master_key.h"

namespace ti::secure {

namespace detail {
struct SrtpContext;  // one libsrtp session with one master key
}

// The most bytes protection adds to a packet: the SRTCP index and the largest tag.
constexpr std::size_t kSrtpMaxOverhead = 4 + 16;

// True when `packet` is RTCP by RFC 5761's rule (packet types 192..223), else it is RTP.
bool is_rtcp(std::span<const std::uint8_t> packet);

// Why a receiver dropped a packet.
enum class SrtpDrop : int {
  malformed = 0,       // too short or not RTP version 2 (nothing to authenticate)
  unknown_sender = 1,  // failed authentication, from an SSRC that has never authenticated
  forged = 2,          // failed authentication, under the SSRC of a sender that has
  // The index of a packet already received, or older than the window: a copy (libsrtp checks
  // the index before it authenticates, so a forgery under an old index counts here too).
  replayed = 3,
};
constexpr std::size_t kSrtpDropKinds = 4;
// "malformed", "unknown-sender", "forged", "replayed": the names in the elements' statistics.
const char* drop_name(SrtpDrop drop);

struct SrtpReceiverStats {
  std::uint64_t packets = 0;
  std::uint64_t passed = 0;
  std::array<std::uint64_t, kSrtpDropKinds> dropped{};
  std::uint64_t keys_added = 0;     // keys accepted after the first
  std::uint64_t rollovers = 0;      // times a newer key came into use
  std::uint64_t senders = 0;        // SSRCs that have authenticated
  std::uint32_t keys_accepted = 0;  // keys accepted now (1, or 2 in a roll-over)
};

struct SrtpVerdict {
  std::optional<SrtpDrop> drop;  // empty: the packet passed
  std::size_t size = 0;          // the RTP or RTCP packet's size when it passed
  std::uint32_t ssrc = 0;
  bool rtcp = false;
  bool new_sender = false;  // the first packet of this SSRC to authenticate
  bool rollover = false;    // the first packet under a newer key
};

class SrtpSender {
 public:
  // Throws core::Error when the key does not fit the suite or libsrtp lacks the suite.
  SrtpSender(SrtpSuite suite, const MasterKey& key);
  ~SrtpSender();
  SrtpSender(const SrtpSender&) = delete;
  SrtpSender& operator=(const SrtpSender&) = delete;

  // Protects every packet from the next one on with `key`. Throws core::Error as the constructor,
  // and for a key this sender has used before: a new session under it would count the packets'
  // indexes from the start again and use its keystream twice.
  void rekey(const MasterKey& key);

  // Protects `packet` (RTP or RTCP), whose `size` bytes are followed by room for at least
  // kSrtpMaxOverhead more; returns the protected size. Throws core::Error, naming the problem,
  // for a packet that is not RTP or RTCP.
  std::size_t protect(std::uint8_t* packet, std::size_t size);

  std::uint64_t packets() const { return packets_; }
  std::uint64_t rekeys() const { return rekeys_; }

 private:
  SrtpSuite suite_;
  std::unique_ptr<detail::SrtpContext> session_;
  std::uint64_t packets_ = 0;
  std::uint64_t rekeys_ = 0;
  std::vector<MasterKey> used_;  // the keys before the one in use
};

class SrtpReceiver {
 public:
  static constexpr std::uint64_t kDefaultGraceNs = 2'000'000'000;
  // `window` packets back are checked for replays (64 to 32768; libsrtp's default is 128).
  // Throws core::Error as SrtpSender.
  SrtpReceiver(SrtpSuite suite, const MasterKey& key, std::uint64_t key_grace_ns = kDefaultGraceNs,
               unsigned window = 1024);
  ~SrtpReceiver();
  SrtpReceiver(const SrtpReceiver&) = delete;
  SrtpReceiver& operator=(const SrtpReceiver&) = delete;

  // Accepts `key` beside the newest key until packets come under it; a third key replaces the
  // older of the two. False (and nothing changes) when it is the newest key already. Throws
  // core::Error for a key accepted before and since replaced or retired: what was sent under it
  // could be replayed to a new session.
  bool add_key(const MasterKey& key);

  // Checks and decrypts `packet` in place at `now_ns` (a monotonic clock); when it passes, its
  // first `size` bytes are the RTP or RTCP packet.
  SrtpVerdict unprotect(std::span<std::uint8_t> packet, std::uint64_t now_ns);

  const SrtpReceiverStats& stats() const { return stats_; }

 private:
  void retire_old_key(std::uint64_t now_ns);
  SrtpSuite suite_;
  std::uint64_t grace_ns_;
  unsigned window_;
  // keys_[0] the older (or only) key, keys_[1] the newer one during a roll-over.
  std::unique_ptr<detail::SrtpContext> keys_[2];
  std::optional<std::uint64_t> retire_at_ns_;  // when keys_[0] goes, once keys_[1] is in use
  std::unordered_set<std::uint32_t> senders_;  // SSRCs that have authenticated
  std::vector<MasterKey> retired_;
  SrtpReceiverStats stats_;
};

}  // namespace ti::secure
