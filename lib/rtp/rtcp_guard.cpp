#include "rtcp_guard.h"

#include <algorithm>
#include <iterator>

#include "core/error.h"

namespace ti::rtp {
namespace {

constexpr std::uint8_t kSenderReport = 200, kReceiverReport = 201;

// Time since `then`; 0 for a `now` before it (the caller's clock need not be strictly monotonic).
std::uint64_t since(std::uint64_t now, std::uint64_t then) {
  return now > then ? now - then : 0;
}

std::uint32_t be32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

}  // namespace

std::optional<std::uint32_t> parse_rtcp_sender(std::span<const std::uint8_t> packet,
                                               std::string& problem) {
  if (packet.size() < 8) {
    problem = std::to_string(packet.size()) + " bytes, shorter than an RTCP report";
    return std::nullopt;
  }
  const std::uint8_t type = packet[1];
  if (type != kSenderReport && type != kReceiverReport) {
    problem = "a compound RTCP packet begins with a sender or receiver report, not type " +
              std::to_string(type);
    return std::nullopt;
  }
  for (std::size_t at = 0; at < packet.size();) {
    if (at + 4 > packet.size() || packet[at] >> 6 != 2) {
      problem = "not RTCP version 2 at byte " + std::to_string(at);
      return std::nullopt;
    }
    const std::size_t length = 4 * (std::size_t(packet[at + 2] << 8 | packet[at + 3]) + 1);
    if (at + length > packet.size()) {
      problem = "a packet of " + std::to_string(length) + " bytes runs past the end at byte " +
                std::to_string(at);
      return std::nullopt;
    }
    at += length;
  }
  return be32(packet.data() + 4);
}

RtcpGuard::RtcpGuard(RtcpGuardSettings settings) : settings_(settings) {
  if (settings_.probation < 1 || settings_.max_sources < 1 || settings_.max_candidates < 1)
    throw core::Error("RTCP guard: probation, sources and candidates must be at least 1");
}

bool RtcpGuard::admit(std::uint32_t ssrc, std::uint64_t now_ns) {
  const auto stale = [&](const Seen& s) { return since(now_ns, s.last_ns) >= settings_.window_ns; };
  std::erase_if(sources_, stale);
  for (Seen& s : sources_)
    if (s.ssrc == ssrc) {
      s.last_ns = now_ns;
      return true;
    }
  auto it = std::find_if(candidates_.begin(), candidates_.end(),
                         [&](const Seen& c) { return c.ssrc == ssrc; });
  if (it != candidates_.end() && since(now_ns, it->first_ns) >= settings_.window_ns)
    *it = {ssrc, 0, now_ns, now_ns};  // its probation starts again
  if (it == candidates_.end()) {
    if (candidates_.size() >= settings_.max_candidates)
      candidates_.erase(
          std::min_element(candidates_.begin(), candidates_.end(),
                           [](const Seen& a, const Seen& b) { return a.last_ns < b.last_ns; }));
    candidates_.push_back({ssrc, 0, now_ns, now_ns});
    it = std::prev(candidates_.end());
  }
  it->last_ns = now_ns;
  if (++it->count < settings_.probation || sources_.size() >= settings_.max_sources)
    return false;
  sources_.push_back(*it);
  candidates_.erase(it);
  ++stats_.sources;
  return true;
}

bool RtcpGuard::push(std::span<const std::uint8_t> packet, std::uint64_t now_ns,
                     std::string& problem) {
  ++stats_.packets;
  const std::optional<std::uint32_t> ssrc = parse_rtcp_sender(packet, problem);
  if (!ssrc) {
    ++stats_.malformed;
    return false;
  }
  if (!admit(*ssrc, now_ns)) {
    ++stats_.unknown;
    problem = "SSRC " + std::to_string(*ssrc) + " is not among the senders let in";
    return false;
  }
  ++stats_.passed;
  return true;
}

}  // namespace ti::rtp
