#include "source_guard.h"

#include <algorithm>

#include "core/error.h"
#include "skel_rtp.h"

namespace ti::rtp {
namespace {

// How long a lost packet can still be repaired: beyond any jitter buffer's latency.
constexpr std::uint64_t kRepairWindowNs = 2'000'000'000;
// Lost packets remembered at most (a burst longer than that is repaired by a key frame).
constexpr std::size_t kMaxMissing = 1024;
// A forward jump of more than this many sequence numbers is no loss to repair.
constexpr std::uint16_t kMaxGap = 1024;
// Time since `then`; 0 for a `now` before it (the caller's clock need not be strictly monotonic).
std::uint64_t since(std::uint64_t now, std::uint64_t then) {
  return now > then ? now - then : 0;
}

std::uint16_t be16(const std::uint8_t* p) {
  return std::uint16_t(p[0] << 8 | p[1]);
}
std::uint32_t be32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

bool skel_header_ok(std::span<const std::uint8_t> payload, std::string& problem) {
  try {
    parse_payload_header(payload);
    return true;
  } catch (const core::Error& e) {
    problem = e.what();
    return false;
  }
}

}  // namespace

std::optional<RtpPacketView> parse_rtp_packet(std::span<const std::uint8_t> packet,
                                              std::string& problem) {
  if (packet.size() < kRtpHeaderBytes) {
    problem = std::to_string(packet.size()) + " bytes, shorter than an RTP header";
    return std::nullopt;
  }
  const std::uint8_t* b = packet.data();
  if (b[0] >> 6 != 2) {
    problem = "not RTP version 2";
    return std::nullopt;
  }
  std::size_t header = kRtpHeaderBytes + 4 * std::size_t(b[0] & 0x0f);
  if (header > packet.size()) {
    problem = "its CSRC list runs past its end";
    return std::nullopt;
  }
  if (b[0] & 0x10) {
    if (header + 4 > packet.size() ||
        header + 4 + 4 * std::size_t(be16(b + header + 2)) > packet.size()) {
      problem = "its header extension runs past its end";
      return std::nullopt;
    }
    header += 4 + 4 * std::size_t(be16(b + header + 2));
  }
  std::size_t end = packet.size();
  if (b[0] & 0x20) {
    const std::size_t padding = b[end - 1];
    if (padding == 0 || header + padding > end) {
      problem = "its padding length does not fit";
      return std::nullopt;
    }
    end -= padding;
  }
  RtpPacketView v;
  v.marker = b[1] & 0x80;
  v.payload_type = b[1] & 0x7f;
  v.seq = be16(b + 2);
  v.timestamp = be32(b + 4);
  v.ssrc = be32(b + 8);
  v.payload = packet.subspan(header, end - header);
  return v;
}

const char* drop_name(GuardDrop kind) {
  switch (kind) {
    case GuardDrop::kNotRtp:
      return "not-rtp";
    case GuardDrop::kPayloadType:
      return "payload-type";
    case GuardDrop::kMalformedPayload:
      return "malformed";
    case GuardDrop::kOtherSender:
      return "other-sender";
    case GuardDrop::kUnrequestedRepair:
      return "unrequested-repair";
  }
  return "?";
}

SourceGuard::SourceGuard(GuardSettings settings) : settings_(settings) {
  if (settings_.probation < 1)
    throw core::Error("source guard: the probation must be at least one packet");
  if (settings_.max_candidates < 1)
    throw core::Error("source guard: room for at least one candidate is needed");
}

void SourceGuard::reset() {
  have_sender_ = false;
  stats_.have_sender = false;
  missing_.clear();
  candidates_.clear();
}

GuardVerdict SourceGuard::dropped(GuardDrop kind, std::string problem) {
  ++stats_.dropped[std::size_t(kind)];
  GuardVerdict v;
  v.drop = kind;
  v.problem = std::move(problem);
  return v;
}

GuardVerdict SourceGuard::push(std::span<const std::uint8_t> packet, std::uint64_t now_ns) {
  ++stats_.packets;
  std::string problem;
  const std::optional<RtpPacketView> p = parse_rtp_packet(packet, problem);
  if (!p)
    return dropped(GuardDrop::kNotRtp, problem);
  if (settings_.rtx_payload_type >= 0 && p->payload_type == settings_.rtx_payload_type)
    return repair(*p, now_ns);
  if (p->payload_type != settings_.payload_type)
    return dropped(GuardDrop::kPayloadType, "payload type " + std::to_string(p->payload_type));
  if (!skel_header_ok(p->payload, problem))
    return dropped(GuardDrop::kMalformedPayload, problem);
  GuardVerdict v =
      have_sender_ && p->ssrc == sender_ ? from_sender(*p, now_ns) : from_other(*p, now_ns);
  if (!v.drop && !v.held)
    ++stats_.passed;
  v.ssrc = p->ssrc;
  return v;
}

GuardVerdict SourceGuard::from_sender(const RtpPacketView& p, std::uint64_t now_ns) {
  // A sender silent for the timeout is taken again only as any other SSRC would be, by
  // probation.
  if (since(now_ns, sender_last_ns_) >= settings_.source_timeout_ns)
    return from_other(p, now_ns);
  sender_last_ns_ = now_ns;
  const std::uint16_t ahead = std::uint16_t(p.seq - highest_seq_);
  if (ahead != 0 && ahead < 0x8000) {
    if (ahead > 1 && ahead <= kMaxGap)
      note_missing(std::uint16_t(highest_seq_ + 1), std::uint16_t(p.seq - 1), now_ns);
    highest_seq_ = p.seq;
  } else if (ahead != 0) {
    fill_missing(p.seq);  // late, or reordered: no longer missing
  }
  return {};
}

SourceGuard::Candidate& SourceGuard::candidate_for(std::uint32_t ssrc) {
  for (Candidate& c : candidates_)
    if (c.ssrc == ssrc)
      return c;
  if (candidates_.size() < settings_.max_candidates) {
    candidates_.push_back({ssrc, 0, 0, 0});
    return candidates_.back();
  }
  // The one heard from longest ago makes room: a real sender, sending all the time, stays.
  Candidate& oldest = *std::min_element(
      candidates_.begin(), candidates_.end(),
      [](const Candidate& a, const Candidate& b) { return a.last_ns < b.last_ns; });
  oldest = {ssrc, 0, 0, 0};
  return oldest;
}

GuardVerdict SourceGuard::from_other(const RtpPacketView& p, std::uint64_t now_ns) {
  if (have_sender_ && since(now_ns, sender_last_ns_) < settings_.source_timeout_ns)
    return dropped(GuardDrop::kOtherSender, "SSRC " + std::to_string(p.ssrc) + " while SSRC " +
                                                std::to_string(sender_) + " sends");
  Candidate& c = candidate_for(p.ssrc);
  c.run = c.run > 0 && p.seq == c.next_seq ? c.run + 1 : 1;
  c.next_seq = std::uint16_t(p.seq + 1);
  c.last_ns = now_ns;
  if (c.run < settings_.probation) {
    ++stats_.probation;
    GuardVerdict v;
    v.held = true;
    v.first_held = c.run == 1;
    return v;
  }
  take(c, now_ns);
  highest_seq_ = p.seq;
  stats_.passed += std::uint64_t(settings_.probation - 1);  // what was held of it
  GuardVerdict v;
  v.new_sender = true;
  return v;
}

void SourceGuard::take(const Candidate& c, std::uint64_t now_ns) {
  have_sender_ = true;
  sender_ = c.ssrc;
  sender_last_ns_ = now_ns;
  missing_.clear();
  candidates_.clear();  // (c is gone with them)
  ++stats_.senders;
  stats_.have_sender = true;
  stats_.sender_ssrc = sender_;
}

GuardVerdict SourceGuard::repair(const RtpPacketView& p, std::uint64_t now_ns) {
  if (!have_sender_)
    return dropped(GuardDrop::kUnrequestedRepair, "a retransmission before any sender");
  if (p.payload.size() < 2)
    return dropped(GuardDrop::kMalformedPayload, "a retransmission without its sequence number");
  std::string problem;
  if (!skel_header_ok(p.payload.subspan(2), problem))
    return dropped(GuardDrop::kMalformedPayload, problem);
  const std::uint16_t original = be16(p.payload.data());
  while (!missing_.empty() && since(now_ns, missing_.front().since_ns) > kRepairWindowNs)
    missing_.pop_front();
  if (!fill_missing(original))
    return dropped(GuardDrop::kUnrequestedRepair,
                   "a retransmission of packet " + std::to_string(original) + ", not missing");
  ++stats_.passed;
  ++stats_.repairs;
  return {};
}

void SourceGuard::note_missing(std::uint16_t from, std::uint16_t to, std::uint64_t now_ns) {
  for (std::uint16_t s = from;; ++s) {
    missing_.push_back({s, now_ns});
    if (missing_.size() > kMaxMissing)
      missing_.pop_front();
    if (s == to)
      break;
  }
}

bool SourceGuard::fill_missing(std::uint16_t seq) {
  const auto it = std::find_if(missing_.begin(), missing_.end(),
                               [seq](const Missing& m) { return m.seq == seq; });
  if (it == missing_.end())
    return false;
  missing_.erase(it);
  return true;
}

}  // namespace ti::rtp
