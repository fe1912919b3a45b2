#include "skel_rtp.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace ti::rtp {

void write_payload_header(const SkelPayloadHeader& h, std::span<std::uint8_t> out) {
  if (out.size() < kSkelPayloadHeaderBytes)
    throw core::Error("X-TI-SKEL payload: no room for the header");
  // Ver (2 bits, 0), K, C, S, E, then 2 reserved bits.
  out[0] = std::uint8_t((h.key ? 0x20 : 0) | (h.config ? 0x10 : 0) | (h.start ? 0x08 : 0) |
                        (h.end ? 0x04 : 0));
  out[1] = 0;
  out[2] = std::uint8_t(h.frame_number >> 8);
  out[3] = std::uint8_t(h.frame_number);
  for (int i = 0; i < 4; ++i)
    out[std::size_t(4 + i)] = std::uint8_t(h.offset >> (24 - 8 * i));
}

SkelPayloadHeader parse_payload_header(std::span<const std::uint8_t> payload) {
  if (payload.size() <= kSkelPayloadHeaderBytes)
    throw core::Error("X-TI-SKEL payload: " + std::to_string(payload.size()) +
                      " bytes, too short for the header and a fragment");
  const std::uint8_t b = payload[0];
  if (b >> 6 != 0)
    throw core::Error("X-TI-SKEL payload: header version " + std::to_string(b >> 6) + ", not 0");
  if ((b & 0x03) != 0 || payload[1] != 0)
    throw core::Error("X-TI-SKEL payload: reserved bits set");
  SkelPayloadHeader h;
  h.key = b & 0x20;
  h.config = b & 0x10;
  h.start = b & 0x08;
  h.end = b & 0x04;
  h.frame_number = std::uint16_t(payload[2] << 8 | payload[3]);
  for (int i = 0; i < 4; ++i)
    h.offset = h.offset << 8 | payload[std::size_t(4 + i)];
  if (h.start && h.offset != 0)
    throw core::Error("X-TI-SKEL payload: a unit's first fragment at offset " +
                      std::to_string(h.offset));
  return h;
}

std::vector<Fragment> plan_fragments(std::size_t unit_bytes, bool key, bool config,
                                     std::uint16_t frame_number, std::size_t max_payload) {
  if (max_payload <= kSkelPayloadHeaderBytes)
    throw core::Error("X-TI-SKEL: a payload of at most " + std::to_string(max_payload) +
                      " bytes leaves no room for a fragment");
  if (unit_bytes == 0 || unit_bytes > kMaxUnitBytes)
    throw core::Error("X-TI-SKEL: a unit of " + std::to_string(unit_bytes) + " bytes (1 .. " +
                      std::to_string(kMaxUnitBytes) + ")");
  const std::size_t room = max_payload - kSkelPayloadHeaderBytes;
  std::vector<Fragment> out;
  out.reserve((unit_bytes + room - 1) / room);
  for (std::size_t offset = 0; offset < unit_bytes; offset += room) {
    Fragment f;
    f.offset = offset;
    f.size = std::min(room, unit_bytes - offset);
    f.header = {key,          config,
                offset == 0,  offset + f.size == unit_bytes,
                frame_number, std::uint32_t(offset)};
    out.push_back(f);
  }
  return out;
}

SkelReassembler::SkelReassembler(std::size_t max_unit_bytes) : max_unit_bytes_(max_unit_bytes) {
  if (max_unit_bytes_ < 1 || max_unit_bytes_ > kMaxUnitBytes)
    throw core::Error("X-TI-SKEL receiver: a maximum unit size of " +
                      std::to_string(max_unit_bytes) + " bytes is outside 1.." +
                      std::to_string(kMaxUnitBytes));
}

void SkelReassembler::reset() {
  active_ = false;
  bytes_ = {};
  have_last_ = false;
  waiting_ = true;
  asked_ = false;
  discont_ = false;
}

void SkelReassembler::start_waiting(ReassemblyResult& out, std::uint32_t timestamp) {
  if (!waiting_) {
    waiting_ = true;
    asked_ = false;
  }
  if (!asked_ || std::uint32_t(timestamp - asked_at_) >= kKeyRequestInterval) {
    out.request_key_frame = true;
    asked_ = true;
    asked_at_ = timestamp;
    ++stats_.key_requests;
  }
}

void SkelReassembler::drop_partial(ReassemblyResult& out, const std::string& why,
                                   std::uint32_t timestamp) {
  if (!active_)
    return;
  active_ = false;
  bytes_ = {};  // its memory too: a unit refused for its size may have been large
  ++out.dropped;
  ++stats_.dropped;
  out.problem = why;
  if (!first_.config) {
    discont_ = true;
    start_waiting(out, timestamp);
  }
}

ReassemblyResult SkelReassembler::push(std::span<const std::uint8_t> payload,
                                       std::uint32_t timestamp, bool discont) {
  ReassemblyResult out;
  ++stats_.packets;
  SkelPayloadHeader h;
  try {
    h = parse_payload_header(payload);
  } catch (const core::Error& e) {
    // It may have been part of a frame: whatever was being joined cannot be trusted.
    ++stats_.malformed;
    out.malformed = true;
    drop_partial(out, e.what(), timestamp);
    out.problem = e.what();
    return out;
  }
  const std::span<const std::uint8_t> data = payload.subspan(kSkelPayloadHeaderBytes);
  if (active_) {
    const bool continues = !discont && !h.start && h.frame_number == first_.frame_number &&
                           h.config == first_.config && h.key == first_.key &&
                           timestamp == timestamp_ && h.offset == bytes_.size();
    if (!continues)
      drop_partial(out,
                   discont ? "packets lost inside frame " + std::to_string(first_.frame_number)
                           : "frame " + std::to_string(first_.frame_number) +
                                 " was not continued where it ended",
                   timestamp);
  }
  if (!active_) {
    if (!h.start) {
      // The unit's start was lost: the rest of it is of no use.
      ++out.dropped;
      ++stats_.dropped;
      out.problem = "a fragment of frame " + std::to_string(h.frame_number) + " without its start";
      if (!h.config) {
        discont_ = true;
        start_waiting(out, timestamp);
      }
      return out;
    }
    active_ = true;
    first_ = h;
    timestamp_ = timestamp;
    bytes_.clear();
  }
  if (bytes_.size() + data.size() > max_unit_bytes_) {
    drop_partial(out, "a unit larger than " + std::to_string(max_unit_bytes_) + " bytes",
                 timestamp);
    return out;
  }
  bytes_.insert(bytes_.end(), data.begin(), data.end());
  if (h.end)
    finish(out);
  return out;
}

void SkelReassembler::finish(ReassemblyResult& out) {
  active_ = false;
  SkelUnit u;
  u.config = first_.config;
  u.key = first_.key;
  u.frame_number = first_.frame_number;
  u.timestamp = timestamp_;
  u.bytes = std::move(bytes_);
  bytes_ = {};
  if (u.config) {
    ++stats_.configs;
    out.units.push_back(std::move(u));
    return;
  }
  if (have_last_ && std::uint16_t(last_frame_ + 1) != u.frame_number) {
    const unsigned missing = std::uint16_t(u.frame_number - last_frame_ - 1);
    stats_.lost_frames += missing;
    out.problem =
        std::to_string(missing) + " frames lost before frame " + std::to_string(u.frame_number);
    discont_ = true;
    if (!u.key)  // a key frame mends the loss itself: nothing to ask for
      start_waiting(out, u.timestamp);
  }
  have_last_ = true;
  last_frame_ = u.frame_number;
  if (waiting_ && !u.key) {
    ++out.dropped;
    ++stats_.dropped;
    if (out.problem.empty())
      out.problem = "frame " + std::to_string(u.frame_number) + " waits for a key frame";
    discont_ = true;
    start_waiting(out, u.timestamp);
    return;
  }
  if (u.key) {
    waiting_ = false;
    asked_ = false;
  }
  u.discont = discont_;
  discont_ = false;
  ++stats_.frames;
  stats_.key_frames += u.key;
  out.units.push_back(std::move(u));
}

}  // namespace ti::rtp
