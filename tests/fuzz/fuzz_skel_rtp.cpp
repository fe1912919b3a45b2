// libFuzzer target for the receiver's side of the skeleton codec's RTP payload format
// (lib/rtp/skel_rtp.h, SkelReassembler): what arrives from the network, packet by packet.
//
// The input is a sequence of packets: a control byte, a 2-byte little-endian timestamp step, a
// 2-byte little-endian length (a length beyond the input takes what is left) and that many bytes
// of RTP payload. Control bit 0: the packet is DISCONT; bit 1: the timestamp steps back instead
// of forward; bit 2: the reassembler is reset (a flush) before it. Bits 3-5 of the first
// packet's control byte set the reassembler's largest unit: 0 the default (4 MiB), k a small one,
// 2^(8 + k) bytes (512 B to 32 kB), so that units beyond it are met. Seeds: rtptiskelpay's packets
// (tests/fuzz/make_corpus.sh).
//
// Besides "no crash" it checks the reassembler's promises on every packet: at most one unit out,
// none out of a refused packet, a unit never empty nor beyond the largest unit, a reason given
// for whatever is dropped or refused, a delta frame passed on only when no key frame was awaited
// and only right after the frame passed on before it, and statistics that add up to what the
// results said, packet by packet.
#include <algorithm>
#include <cstdint>
#include <span>

#include "rtp/skel_rtp.h"

namespace {

void check(bool ok) {
  if (!ok)
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const unsigned largest = size ? (data[0] >> 3) & 7 : 0;
  const std::size_t max_unit =
      largest ? std::size_t(1) << (8 + largest) : ti::rtp::kDefaultMaxUnitBytes;
  ti::rtp::SkelReassembler reassembler(max_unit);
  ti::rtp::ReassemblyStats expected;  // the sums of the results
  std::uint32_t timestamp = 0;
  bool have_passed = false;  // a frame (not a config unit) was passed on since the last reset
  std::uint16_t last_passed = 0;
  std::size_t at = 0;
  while (at + 5 <= size) {
    const std::uint8_t control = data[at];
    const std::uint32_t step = std::uint32_t(data[at + 1] | data[at + 2] << 8);
    std::size_t n = std::size_t(data[at + 3] | data[at + 4] << 8);
    at += 5;
    n = std::min(n, size - at);
    const std::span<const std::uint8_t> payload(data + at, n);
    at += n;
    timestamp = control & 2 ? timestamp - step : timestamp + step;
    if (control & 4) {
      reassembler.reset();
      have_passed = false;
      check(reassembler.waiting_for_key_frame());
    }

    const bool was_waiting = reassembler.waiting_for_key_frame();
    const ti::rtp::ReassemblyResult r = reassembler.push(payload, timestamp, control & 1);
    check(r.units.size() <= 1);
    check(!r.malformed || (r.units.empty() && !r.problem.empty()));
    check(r.dropped == 0 || !r.problem.empty());
    check(r.dropped <= 2);  // the partial unit, and the packet's own unit
    ++expected.packets;
    expected.malformed += r.malformed;
    expected.dropped += r.dropped;
    expected.key_requests += r.request_key_frame;
    for (const ti::rtp::SkelUnit& u : r.units) {
      check(!u.bytes.empty() && u.bytes.size() <= max_unit);
      check(u.timestamp == timestamp);  // a unit ends with the packet that completes it
      if (u.config) {
        ++expected.configs;
        continue;
      }
      ++expected.frames;
      expected.key_frames += u.key;
      if (u.key) {
        check(!reassembler.waiting_for_key_frame());
      } else {
        check(!was_waiting);
        check(have_passed && std::uint16_t(last_passed + 1) == u.frame_number);
      }
      have_passed = true;
      last_passed = u.frame_number;
    }
    const ti::rtp::ReassemblyStats& s = reassembler.stats();
    check(s.packets == expected.packets && s.malformed == expected.malformed &&
          s.dropped == expected.dropped && s.key_requests == expected.key_requests &&
          s.frames == expected.frames && s.key_frames == expected.key_frames &&
          s.configs == expected.configs);
  }
  return 0;
}
