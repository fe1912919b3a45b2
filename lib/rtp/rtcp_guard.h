// Which RTCP packets a site receiver lets in (docs/reliability.md, "A hostile sender"): compound
// packets that are RTCP (RFC 3550, 6.1: they begin with a sender or receiver report, and their
// lengths add up), from a bounded set of senders. Every new SSRC in an RTCP packet became a
// source inside the RTP session: 35,000 reports with random SSRCs grew a receiver by 23 MB.
//
// An SSRC is let in after `probation` compound packets within `window_ns` (a real sender reports
// every few seconds; a flood of one-packet SSRCs never qualifies), at most `max_sources` at once;
// one silent for `window_ns` makes room. Candidates are kept in a bounded table, the one heard
// from longest ago making room. Nothing here needs the RTP stream's own guard: a receiver decodes
// without any report from its sender, and the reports it lets in cost a bounded number of
// sources.
//
// Thread-safety: one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace ti::rtp {

// The sender SSRC of a compound RTCP packet, or nullopt with `problem` set.
std::optional<std::uint32_t> parse_rtcp_sender(std::span<const std::uint8_t> packet,
                                               std::string& problem);

struct RtcpGuardSettings {
  int probation = 2;
  std::size_t max_sources = 4;
  std::uint64_t window_ns = 30'000'000'000;
  std::size_t max_candidates = 64;
};

struct RtcpGuardStats {
  std::uint64_t packets = 0, passed = 0;
  std::uint64_t malformed = 0;  // not compound RTCP
  std::uint64_t unknown = 0;    // of an SSRC not let in (in probation, or no room)
  std::uint64_t sources = 0;    // SSRCs let in so far
};

class RtcpGuard {
 public:
  explicit RtcpGuard(RtcpGuardSettings settings = {});
  // True when the packet passes; otherwise `problem` says why.
  bool push(std::span<const std::uint8_t> packet, std::uint64_t now_ns, std::string& problem);
  const RtcpGuardStats& stats() const { return stats_; }

 private:
  struct Seen {
    std::uint32_t ssrc = 0;
    int count = 0;
    std::uint64_t first_ns = 0, last_ns = 0;
  };
  bool admit(std::uint32_t ssrc, std::uint64_t now_ns);

  RtcpGuardSettings settings_;
  RtcpGuardStats stats_;
  std::vector<Seen> sources_;     // let in
  std::vector<Seen> candidates_;  // in probation
};

}  // namespace ti::rtp
