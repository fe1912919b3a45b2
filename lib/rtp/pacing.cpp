#include "pacing.h"

#include <algorithm>

namespace ti::rtp {

std::vector<PacketGroup> plan_pacing(std::span<const std::size_t> packet_bytes,
                                     std::uint64_t window_ns, std::uint64_t min_gap_ns,
                                     std::size_t min_burst_bytes) {
  std::vector<PacketGroup> out;
  if (packet_bytes.empty())
    return out;
  std::uint64_t total = 0;
  for (const std::size_t b : packet_bytes)
    total += std::max<std::size_t>(b, 1);
  std::uint64_t k = packet_bytes.size();
  k = std::min(k, min_gap_ns > 0 ? window_ns / min_gap_ns : window_ns);
  k = std::min<std::uint64_t>(k, min_burst_bytes > 0 ? total / min_burst_bytes : total);
  k = std::max<std::uint64_t>(k, 1);
  std::uint64_t before = 0;  // bytes of the packets before packet i
  for (std::size_t i = 0; i < packet_bytes.size(); ++i) {
    const std::uint64_t g = before * k / total;
    const std::uint64_t offset = g * window_ns / k;
    if (out.empty() || out.back().offset_ns != offset)
      out.push_back({i, 0, offset});
    ++out.back().count;
    before += std::max<std::size_t>(packet_bytes[i], 1);
  }
  return out;
}

std::vector<PacketGroup> plan_rest(std::span<const std::size_t> packet_bytes, std::size_t first,
                                   std::uint64_t now_ns, std::uint64_t end_ns) {
  first = std::min(first, packet_bytes.size());
  std::vector<PacketGroup> out =
      plan_pacing(packet_bytes.subspan(first), end_ns > now_ns ? end_ns - now_ns : 0);
  for (PacketGroup& g : out)
    g.first += first;
  return out;
}

FramePacer::Plan FramePacer::plan(std::span<const std::size_t> packet_bytes, std::uint64_t due_ns,
                                  std::uint64_t now_ns, std::uint64_t window_ns) {
  lateness_[count_ % kLatenessFrames] = now_ns > due_ns ? now_ns - due_ns : 0;
  ++count_;
  const std::size_t seen = std::min(count_, kLatenessFrames);
  const std::uint64_t floor = *std::min_element(lateness_, lateness_ + seen);
  const std::uint64_t start = due_ns + floor, end = start + window_ns;
  Plan p;
  p.end_ns = end;
  if (now_ns <= start) {
    p.start_ns = start;
    p.groups = plan_pacing(packet_bytes, window_ns);
    return p;
  }
  p.start_ns = now_ns;
  p.compressed = true;
  p.late = now_ns >= end;
  p.groups = plan_pacing(packet_bytes, p.late ? 0 : end - now_ns);
  return p;
}

}  // namespace ti::rtp
