// libFuzzer target for the site receiver's guards (lib/rtp/source_guard.h, lib/rtp/rtcp_guard.h):
// the RTP header and compound RTCP parsers and the rules over a stream of packets. The input is
// cut into packets (a 2-byte length before each, and a byte of time step after it, in
// milliseconds); each goes to the RTP guard, or, when the step's top bit is set, to the RTCP
// guard. Checked: every verdict is one of pass, hold or drop; what is held stays within its
// bound and is released only for the sender just taken; a packet passes (other than a
// retransmission) only from the sender; the statistics add up.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "rtp/rtcp_guard.h"
#include "rtp/source_guard.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ti::rtp::GuardSettings settings;
  settings.rtx_payload_type = 97;
  settings.max_candidates = 8;
  ti::rtp::SourceGuard guard(settings);
  ti::rtp::HeldPackets<std::uint32_t> held(settings.max_candidates,
                                           std::size_t(settings.probation));
  ti::rtp::RtcpGuard rtcp;
  std::uint64_t now = 0, rtp_packets = 0, rtcp_packets = 0;
  std::size_t at = 0;
  while (at + 3 <= size) {
    const std::size_t n = std::size_t(data[at]) | std::size_t(data[at + 1]) << 8;
    const std::uint8_t step = data[at + 2];
    at += 3;
    if (at + n > size)
      break;
    const std::span<const std::uint8_t> packet(data + at, n);
    at += n;
    now += std::uint64_t(step & 0x7f) * 1'000'000 * (step & 0x40 ? 20 : 1);
    if (step & 0x80) {
      std::string problem;
      ++rtcp_packets;
      if (!rtcp.push(packet, now, problem) && problem.empty())
        __builtin_trap();
      continue;
    }
    ++rtp_packets;
    const ti::rtp::GuardVerdict v = guard.push(packet, now);
    if (int(bool(v.drop)) + int(v.held) > 1 || (v.new_sender && (v.drop || v.held)))
      __builtin_trap();
    if (v.drop && v.problem.empty())
      __builtin_trap();
    if (v.held)
      held.hold(v.ssrc, v.first_held, v.ssrc);
    if (held.size() > settings.max_candidates * std::size_t(settings.probation))
      __builtin_trap();
    if (v.new_sender)
      for (const std::uint32_t ssrc : held.release(v.ssrc))
        if (ssrc != v.ssrc)
          __builtin_trap();
    const bool repair = packet.size() > 1 && (packet[1] & 0x7f) == 97;
    if (!v.drop && !v.held && !repair &&
        (!guard.stats().have_sender || guard.stats().sender_ssrc != v.ssrc))
      __builtin_trap();
  }
  const ti::rtp::GuardStats& s = guard.stats();
  std::uint64_t dropped = 0;
  for (const std::uint64_t d : s.dropped)
    dropped += d;
  if (s.packets != rtp_packets || dropped > s.packets || s.passed > s.packets)
    __builtin_trap();
  const ti::rtp::RtcpGuardStats& r = rtcp.stats();
  if (r.packets != rtcp_packets || r.passed + r.malformed + r.unknown != r.packets ||
      r.sources > r.passed)
    __builtin_trap();
  return 0;
}
