// Which RTP packets a site receiver lets in (docs/reliability.md, "A hostile sender"): packets
// that are RTP, of the stream's payload type, carrying a well-formed X-TI-SKEL payload header,
// from one sender at a time. Anyone who can reach a UDP port can send to it; without this, every
// new SSRC became a source (and a new pad) inside the RTP session, and a stream's restart or two
// stray packets ended the receiver.
//
// The sender: the first SSRC to send `probation` packets in sequence is taken; another SSRC is
// taken only after the current one has been silent for `source_timeout_ns` (a sender restarted
// comes back with a new SSRC), by the same probation. While a sender sends, other SSRCs' packets
// are dropped; a candidate's packets in probation are held (HeldPackets) and pass, in order,
// when it is taken, so that a stream loses nothing to its probation.
// Candidates are kept in a bounded table, so that a flood of one-packet SSRCs costs nothing and
// cannot push out a real sender on its way through probation.
//
// Retransmissions (RFC 4588, their own payload type and SSRC) are let in only when they repair a
// packet the current sender's sequence numbers show missing, so that they too open no source.
//
// Authentication is not this: a sender who copies the current SSRC and sequence numbers gets
// in. Against that the link must be authenticated (SRTP).
//
// Thread-safety: one thread at a time.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace ti::rtp {

// The fixed part of an RTP header (RFC 3550, 5.1) and where the payload is.
struct RtpPacketView {
  std::uint8_t payload_type = 0;
  bool marker = false;
  std::uint16_t seq = 0;
  std::uint32_t timestamp = 0, ssrc = 0;
  std::span<const std::uint8_t> payload;
};

// The packet's header, or nullopt with `problem` set ("not RTP version 2", "its CSRC list runs
// past its end", ...).
std::optional<RtpPacketView> parse_rtp_packet(std::span<const std::uint8_t> packet,
                                              std::string& problem);

enum class GuardDrop : std::size_t {
  kNotRtp,             // not an RTP packet (too short, another version, lengths that do not hold)
  kPayloadType,        // neither the stream's payload type nor its retransmissions'
  kMalformedPayload,   // no well-formed X-TI-SKEL payload header
  kOtherSender,        // another SSRC while the current sender sends
  kUnrequestedRepair,  // a retransmission of nothing known missing
};
inline constexpr std::size_t kGuardDropKinds = 5;
// "not-rtp", "payload-type", "malformed", "other-sender", "unrequested-repair".
const char* drop_name(GuardDrop kind);

struct GuardSettings {
  std::uint8_t payload_type = 96;
  int rtx_payload_type = -1;  // -1: no retransmissions expected
  int probation = 3;          // packets in sequence before a new SSRC is taken
  std::uint64_t source_timeout_ns = 500'000'000;
  std::size_t max_candidates = 64;
};

struct GuardStats {
  std::uint64_t packets = 0, passed = 0, repairs = 0;
  std::uint64_t probation = 0;  // packets held in a candidate's probation (passed if it is taken)
  std::array<std::uint64_t, kGuardDropKinds> dropped{};
  std::uint64_t senders = 0;  // SSRCs taken (the first sender, then one per change)
  bool have_sender = false;
  std::uint32_t sender_ssrc = 0;
};

struct GuardVerdict {
  std::optional<GuardDrop> drop;  // nullopt: the packet passes (or is held)
  std::uint32_t ssrc = 0;         // the packet's, when it is RTP
  bool held = false;              // in its SSRC's probation: hold it
  bool first_held = false;        // held, and its SSRC's run starts again with it
  bool new_sender = false;  // it passes as the first packet of a sender just taken, after what
                            // was held of that SSRC
  std::string problem;      // why it was dropped
};

// The packets a guard holds in probation: per SSRC, the current run of at most `per_source`
// packets, for at most `sources` SSRCs (the oldest forgotten first, as the guard's candidates).
template <class Packet>
class HeldPackets {
 public:
  HeldPackets(std::size_t sources, std::size_t per_source)
      : sources_(sources), per_source_(per_source) {}

  void hold(std::uint32_t ssrc, bool first, Packet p) {
    auto it =
        std::find_if(held_.begin(), held_.end(), [&](const auto& h) { return h.first == ssrc; });
    if (it == held_.end()) {
      if (held_.size() >= sources_)
        held_.pop_front();
      held_.emplace_back(ssrc, std::vector<Packet>());
      it = std::prev(held_.end());
    }
    if (first)
      it->second.clear();
    if (it->second.size() < per_source_)
      it->second.push_back(std::move(p));
  }
  // What was held of `ssrc`, oldest first; every other SSRC's packets are forgotten.
  std::vector<Packet> release(std::uint32_t ssrc) {
    std::vector<Packet> out;
    for (auto& h : held_)
      if (h.first == ssrc)
        out = std::move(h.second);
    held_.clear();
    return out;
  }
  void clear() { held_.clear(); }
  std::size_t size() const {
    std::size_t n = 0;
    for (const auto& h : held_)
      n += h.second.size();
    return n;
  }

 private:
  std::size_t sources_, per_source_;
  std::deque<std::pair<std::uint32_t, std::vector<Packet>>> held_;
};

class SourceGuard {
 public:
  explicit SourceGuard(GuardSettings settings = {});

  // One packet (the whole RTP packet) arriving at `now_ns` on a monotonic clock.
  GuardVerdict push(std::span<const std::uint8_t> packet, std::uint64_t now_ns);
  // Forgets the sender and the candidates (statistics stay).
  void reset();

  const GuardStats& stats() const { return stats_; }
  const GuardSettings& settings() const { return settings_; }

 private:
  struct Candidate {
    std::uint32_t ssrc = 0;
    std::uint16_t next_seq = 0;
    int run = 0;
    std::uint64_t last_ns = 0;
  };

  GuardVerdict from_sender(const RtpPacketView& p, std::uint64_t now_ns);
  GuardVerdict from_other(const RtpPacketView& p, std::uint64_t now_ns);
  GuardVerdict repair(const RtpPacketView& p, std::uint64_t now_ns);
  GuardVerdict dropped(GuardDrop kind, std::string problem);
  Candidate& candidate_for(std::uint32_t ssrc);
  void take(const Candidate& c, std::uint64_t now_ns);
  void note_missing(std::uint16_t from, std::uint16_t to, std::uint64_t now_ns);
  bool fill_missing(std::uint16_t seq);

  GuardSettings settings_;
  GuardStats stats_;
  bool have_sender_ = false;
  std::uint32_t sender_ = 0;
  std::uint64_t sender_last_ns_ = 0;
  std::uint16_t highest_seq_ = 0;
  struct Missing {
    std::uint16_t seq;
    std::uint64_t since_ns;
  };
  std::deque<Missing> missing_;  // the sender's sequence numbers known lost, oldest first
  std::vector<Candidate> candidates_;
};

}  // namespace ti::rtp
