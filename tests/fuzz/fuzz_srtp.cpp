// libFuzzer target for the site link's SRTP and SRTCP (lib/secure/srtp_session.h): libsrtp's
// parsers behind the receiver, and the receiver's rules over a stream of packets. The first byte
// picks the suite; the rest is cut into packets (a 2-byte length before each, then a control
// byte). Bit 0 of the control byte: the packet goes through the sender first (when it is RTP or
// RTCP); bit 1: then one byte of it is flipped (its place from the control byte's top bits);
// bit 2: before it, both sides roll over to a second key (receiver first). Bits 3-4 step the
// clock. Checked: while the receiver has had every packet the sender protected, unaltered, each
// of them passes (the windows are the same on both sides, so a copy the sender let through is
// never a replay to the receiver; once one is lost to an alteration, the two may count a jump of
// the sequence numbers into different rollover counters, as RFC 3711 has it); what passes is no
// longer than what came; the statistics add up.
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

#include "core/error.h"
#include "secure/srtp_session.h"

namespace {

ti::secure::MasterKey key(ti::secure::SrtpSuite suite, std::uint8_t first) {
  std::vector<std::uint8_t> bytes(ti::secure::master_key_bytes(suite));
  std::iota(bytes.begin(), bytes.end(), first);
  return ti::secure::MasterKey(std::move(bytes));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1)
    return 0;
  const auto suite = ti::secure::SrtpSuite(data[0] % ti::secure::kSrtpSuites);
  ti::secure::SrtpSender sender(suite, key(suite, 1));
  // 128 packets back, as libsrtp's sender checks its own.
  ti::secure::SrtpReceiver receiver(suite, key(suite, 1), 10'000'000, 128);
  bool rolled = false;
  bool in_step = true;  // the receiver has had every packet the sender protected
  std::uint64_t now = 0;
  std::size_t at = 1;
  while (at + 3 <= size) {
    const std::size_t n = std::size_t(data[at]) | std::size_t(data[at + 1]) << 8;
    const std::uint8_t control = data[at + 2];
    at += 3;
    if (at + n > size)
      break;
    std::vector<std::uint8_t> packet(data + at, data + at + n);
    at += n;
    now += std::uint64_t((control >> 3) & 3) * 4'000'000;
    if ((control & 4) && !rolled) {
      receiver.add_key(key(suite, 101));
      sender.rekey(key(suite, 101));
      rolled = true;
    }
    bool genuine = false;
    if (control & 1) {
      packet.resize(n + ti::secure::kSrtpMaxOverhead);
      try {
        packet.resize(sender.protect(packet.data(), n));
        genuine = true;
      } catch (const ti::core::Error&) {
        packet.resize(n);
      }
    }
    if ((control & 2) && !packet.empty()) {
      packet[std::size_t(control >> 5) * 7 % packet.size()] ^= 0x5a;
      in_step = in_step && !genuine;
      genuine = false;
    }
    const std::size_t came = packet.size();
    const ti::secure::SrtpVerdict v = receiver.unprotect(packet, now);
    if (genuine && in_step && v.drop)
      __builtin_trap();
    if (!v.drop && v.size > came)
      __builtin_trap();
  }
  const ti::secure::SrtpReceiverStats& s = receiver.stats();
  std::uint64_t dropped = 0;
  for (const std::uint64_t d : s.dropped)
    dropped += d;
  if (s.passed + dropped != s.packets)
    __builtin_trap();
  return 0;
}
