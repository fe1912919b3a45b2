// The RTP payload format of the skeleton codec (docs/rtp-payload.md): the 8-byte payload header,
// how a unit (a frame, or the stream's config frame) is cut into fragments for the MTU, and the
// receiver's side: reassembly, loss detection, and when to ask for a key frame. No GStreamer
// here: rtptiskelpay and rtptiskeldepay wrap it.
//
// Thread-safety: the functions are pure; a SkelReassembler is used by one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ti::rtp {

inline constexpr std::size_t kSkelPayloadHeaderBytes = 8;
inline constexpr std::size_t kRtpHeaderBytes = 12;  // without CSRCs or extensions
inline constexpr std::uint32_t kSkelClockRate = 90000;
// The largest unit the format carries: the bitstream's largest frame (64 MiB of body, header and
// CRC).
inline constexpr std::size_t kMaxUnitBytes = (64u << 20) + 20;
// The largest unit a receiver reassembles unless told otherwise: about fifteen times a studio
// key frame (200-300 kB), and a bound on what a unit that never ends can cost.
inline constexpr std::size_t kDefaultMaxUnitBytes = 4u << 20;

struct SkelPayloadHeader {
  bool key = false;     // K: a key frame, or the config unit before one
  bool config = false;  // C: a config unit
  bool start = false;   // S: the unit's first fragment
  bool end = false;     // E: the unit's last fragment
  std::uint16_t frame_number = 0;
  std::uint32_t offset = 0;  // of the fragment in the unit, bytes
  friend bool operator==(const SkelPayloadHeader&, const SkelPayloadHeader&) = default;
};

// Writes the header into the first kSkelPayloadHeaderBytes of `out`.
void write_payload_header(const SkelPayloadHeader& h, std::span<std::uint8_t> out);
// Reads the header at the start of a payload; throws core::Error ("X-TI-SKEL payload: ...") for
// a payload too short to hold a fragment, another version or reserved bits set.
SkelPayloadHeader parse_payload_header(std::span<const std::uint8_t> payload);

// One packet of a unit: its header and which bytes of the unit follow it.
struct Fragment {
  SkelPayloadHeader header;
  std::size_t offset = 0, size = 0;
};

// The fragments of a unit of `unit_bytes` (at least 1) bytes, each payload (header and bytes) at
// most `max_payload` bytes. Throws core::Error when max_payload leaves no room for a byte, or
// the unit is empty or larger than kMaxUnitBytes.
std::vector<Fragment> plan_fragments(std::size_t unit_bytes, bool key, bool config,
                                     std::uint16_t frame_number, std::size_t max_payload);

// The payload size for an MTU: what is left of it after the RTP header (0 when nothing is).
inline std::size_t max_payload_for_mtu(std::size_t mtu) {
  return mtu > kRtpHeaderBytes ? mtu - kRtpHeaderBytes : 0;
}

// A complete unit out of the reassembler.
struct SkelUnit {
  bool config = false, key = false;
  std::uint16_t frame_number = 0;
  std::uint32_t timestamp = 0;  // RTP, 90 kHz
  bool discont = false;         // frames were dropped or lost before this one
  std::vector<std::uint8_t> bytes;
};

struct ReassemblyResult {
  std::vector<SkelUnit> units;     // complete units to pass on, in order (at most one)
  bool request_key_frame = false;  // ask upstream for a key frame now
  std::size_t dropped = 0;         // units (partial or whole) dropped because of this packet
  bool malformed = false;          // the packet itself was refused
  std::string problem;             // why, when something was dropped ("" otherwise)
};

struct ReassemblyStats {
  std::uint64_t packets = 0, frames = 0, key_frames = 0, configs = 0;
  std::uint64_t malformed = 0;     // packets refused
  std::uint64_t lost_frames = 0;   // gaps in the frame numbers (frames never seen)
  std::uint64_t dropped = 0;       // partial units and frames dropped while waiting
  std::uint64_t key_requests = 0;  // requests made
};

// The receiver's rules (docs/rtp-payload.md, "Receiver"): fragments are joined while they
// continue the unit; a gap, a malformed packet or a missing frame number drops what depends on
// it, and then delta frames are dropped until a key frame is complete, with a key frame asked
// for at once and every kKeyRequestInterval of RTP time while none comes. Config units pass
// whenever they are complete. It starts waiting for a key frame (a receiver may join a stream
// anywhere), and asks for one as soon as it has to drop something.
class SkelReassembler {
 public:
  // A third of a second: a requested key frame has arrived, repaired, by then, or it will not.
  static constexpr std::uint32_t kKeyRequestInterval = kSkelClockRate / 3;

  // Units longer than `max_unit_bytes` (at most kMaxUnitBytes) are dropped, their memory freed.
  explicit SkelReassembler(std::size_t max_unit_bytes = kDefaultMaxUnitBytes);

  // One RTP packet's payload and timestamp; `discont` when packets may be missing just before it
  // (a gap in the sequence numbers, or a DISCONT buffer).
  ReassemblyResult push(std::span<const std::uint8_t> payload, std::uint32_t timestamp,
                        bool discont);
  // Forgets the partial unit and waits for a key frame again (a flush); the statistics stay.
  void reset();

  bool waiting_for_key_frame() const { return waiting_; }
  const ReassemblyStats& stats() const { return stats_; }

 private:
  void drop_partial(ReassemblyResult& out, const std::string& why, std::uint32_t timestamp);
  void start_waiting(ReassemblyResult& out, std::uint32_t timestamp);
  void finish(ReassemblyResult& out);

  std::size_t max_unit_bytes_;
  // The unit being reassembled.
  bool active_ = false;
  SkelPayloadHeader first_;
  std::uint32_t timestamp_ = 0;
  std::vector<std::uint8_t> bytes_;

  bool have_last_ = false;  // a frame unit was complete
  std::uint16_t last_frame_ = 0;
  bool waiting_ = true;
  bool asked_ = false;  // since waiting began
  std::uint32_t asked_at_ = 0;
  bool discont_ = false;  // the next frame passed on follows dropped ones
  ReassemblyStats stats_;
};

}  // namespace ti::rtp
