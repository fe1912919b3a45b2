// The CPU cost of the site link's protection (lib/secure/srtp_session.h): protecting and checking
// one RTP packet of the default MTU (1400 bytes), for each suite; and a receiver's cost for a
// packet that fails authentication (a flood without the key). Run:
//   build/tests/bench_srtp --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and quote the medians (docs/security.md).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "secure/srtp_session.h"

namespace {

constexpr std::size_t kPacket = 1400;

std::vector<std::uint8_t> rtp_packet(std::uint16_t seq) {
  std::vector<std::uint8_t> p(kPacket + ti::secure::kSrtpMaxOverhead, 0x5a);
  const std::uint8_t header[12] = {
      0x80, 96, std::uint8_t(seq >> 8), std::uint8_t(seq), 0, 0, 0, 1, 0, 0, 0x12, 0x34};
  std::copy(header, header + 12, p.begin());
  return p;
}

// Protect, then check at the receiver: a packet's whole cost over the link.
void BM_ProtectAndCheck(benchmark::State& state) {
  const auto suite = ti::secure::SrtpSuite(state.range(0));
  const ti::secure::MasterKey key = ti::secure::random_key(suite);
  ti::secure::SrtpSender sender(suite, key);
  ti::secure::SrtpReceiver receiver(suite, key);
  std::uint16_t seq = 0;
  for (auto _ : state) {
    std::vector<std::uint8_t> p = rtp_packet(seq++);
    p.resize(sender.protect(p.data(), kPacket));
    const ti::secure::SrtpVerdict v = receiver.unprotect(p, 0);
    if (v.drop)
      state.SkipWithError("a packet was dropped");
    benchmark::DoNotOptimize(p.data());
  }
  state.SetLabel(std::string(ti::secure::suite_name(suite)));
  state.SetBytesProcessed(state.iterations() * kPacket);
}
BENCHMARK(BM_ProtectAndCheck)->DenseRange(0, 3);

// A packet under another key: what a flood without the key costs the receiver.
void BM_RefuseForged(benchmark::State& state) {
  const auto suite = ti::secure::SrtpSuite(state.range(0));
  ti::secure::SrtpSender stranger(suite, ti::secure::random_key(suite));
  ti::secure::SrtpReceiver receiver(suite, ti::secure::random_key(suite));
  std::vector<std::uint8_t> forged = rtp_packet(1);
  forged.resize(stranger.protect(forged.data(), kPacket));
  for (auto _ : state) {
    std::vector<std::uint8_t> p = forged;
    benchmark::DoNotOptimize(receiver.unprotect(p, 0));
  }
  state.SetLabel(std::string(ti::secure::suite_name(suite)));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RefuseForged)->DenseRange(0, 3);

}  // namespace

BENCHMARK_MAIN();
