// Packet pacing for rtptiskelpay (docs/rtp-payload.md, "Pacing"): when the packets of a frame are
// sent, so that a key frame of hundreds of kilobytes does not reach the receiver's socket buffer
// as one burst. The arithmetic only; the payloader waits on its clock. All times are nanoseconds
// on one clock (the payloader's: GstClockTime).
//
// Thread-safety: plan_pacing and plan_rest are pure; a FramePacer is used by one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::rtp {

// The shortest wait between two groups of packets: shorter ones cost a wake-up each and spread
// nothing that a socket buffer cannot hold anyway.
inline constexpr std::uint64_t kMinPacingGapNs = 1'000'000;
// The fewest bytes of packets sent together (on average): a frame of less than twice this goes
// at once, a larger one in groups of at least this much (about 12 packets at the default MTU),
// so that the small delta frames gain no delay from pacing.
inline constexpr std::size_t kMinPacingBurstBytes = 16 * 1024;

// Packets [first, first + count) of a frame, sent offset_ns after the frame's start.
struct PacketGroup {
  std::size_t first = 0, count = 0;
  std::uint64_t offset_ns = 0;
  friend bool operator==(const PacketGroup&, const PacketGroup&) = default;
};

// Spreads packets of the given sizes (bytes, each at least 1) over window_ns: k groups, group g
// at g * window_ns / k, holding the packets whose first byte lies in the g-th k-th of the frame's
// bytes (groups left empty by a packet larger than that are skipped). k is the largest count
// that keeps the groups at least min_gap_ns apart and of at least min_burst_bytes each (on
// average), and at most one group per packet; 1 (everything at offset 0) for a frame that is
// small, a window shorter than min_gap_ns, or no packets at all (then no group).
std::vector<PacketGroup> plan_pacing(std::span<const std::size_t> packet_bytes,
                                     std::uint64_t window_ns,
                                     std::uint64_t min_gap_ns = kMinPacingGapNs,
                                     std::size_t min_burst_bytes = kMinPacingBurstBytes);

// The sender fell behind (a wait ended late): packets [first, end) planned again over what is
// left of the window, now_ns to end_ns (at once when nothing is), the offsets from now_ns. So
// a late wake-up sends one group and spreads the rest instead of sending every group that has
// come due in one burst.
std::vector<PacketGroup> plan_rest(std::span<const std::size_t> packet_bytes, std::size_t first,
                                   std::uint64_t now_ns, std::uint64_t end_ns);

// When the groups of successive frames are sent. A frame is due at due_ns (the payloader: base
// time + running time + the pipeline's latency, when a sink that syncs to the clock would play
// it), and its window is [start, start + window_ns) with start = due_ns + the lateness floor:
// the least lateness (now - due, 0 when early) of the last kLatenessFrames frames, this one
// included. A pipeline whose sinks do not sync delivers every frame late by its processing time;
// the floor keeps the frames paced from when they usually come. A frame later than the floor is
// compressed into what is left of its window, and one later than its whole window is sent at
// once: delay never accumulates from one frame to the next.
class FramePacer {
 public:
  static constexpr std::size_t kLatenessFrames = 32;

  struct Plan {
    std::vector<PacketGroup> groups;
    std::uint64_t start_ns = 0;  // the clock time of offset 0: the first group's
    std::uint64_t end_ns = 0;    // the end of the window
    bool compressed = false;     // the frame came after its window began
    bool late = false;           // ... or after it ended: sent at once
  };

  // The plan for a frame of these packets, due at due_ns, seen at now_ns.
  Plan plan(std::span<const std::size_t> packet_bytes, std::uint64_t due_ns, std::uint64_t now_ns,
            std::uint64_t window_ns);
  // Forgets the lateness of past frames (a flush, a new base time or latency).
  void reset() { count_ = 0; }

 private:
  std::uint64_t lateness_[kLatenessFrames] = {};
  std::size_t count_ = 0;  // frames seen since the reset (the ring holds the last ones)
};

}  // namespace ti::rtp
