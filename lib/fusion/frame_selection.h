// Which clusters' frames make up one fused frame: the rig's capture instants.
//
// A triggered rig captures every cluster at the same instants, one frame period apart; each
// input (a cluster's stream) offers its next frame's running time, or nothing yet. Each frame
// belongs to the capture instant nearest to it, if it lies within the tolerance of it; a fused
// frame is one instant with every input's frame that belongs to it.
//
// The instants are followed, not assumed: the first is the median of the frames offered up to
// twice the tolerance after the earliest one (all frames of one instant, when each lies within
// the tolerance of it); each next one is a period after
// the last, moved to the median of the last one's frames when more than half of the inputs took
// part (so the instants follow a rig whose trigger runs a little off the nominal rate, but one
// drifting cluster does not pull them). After a gap that no input has a frame for, the instant
// goes to the one on the grid nearest to the earliest offered frame, or to that frame when it is
// too far from every instant of the grid (the rig restarted with another phase).
//
// A frame that comes for an instant already given (within the tolerance of it, or before it) is
// late; one between two instants, beyond the tolerance of both, belongs to none (a clock that
// drifted too far). Both are dropped, never fused on their own: no instant is given twice.
//
// Without a period (the frame rate is not known), every fused frame starts at the earliest
// offered frame and takes every other frame within the tolerance after it.
//
// Times are running times in nanoseconds (GstClockTime values; no GStreamer types here).
// Thread-safety: a value type (CaptureInstants) and pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace ti::fusion {

struct FrameSelection {
  std::uint64_t time_ns = 0;  // the fused frame's time: its capture instant
  std::vector<bool> members;  // per input: its offered frame belongs to this fused frame
};

// What becomes of an input's offered frame before a fused frame is selected.
enum class FrameFate {
  kKeep,       // it may belong to the next instant or a later one
  kLate,       // it is for an instant already given (or given up): dropped
  kUnmatched,  // it lies between two instants, beyond the tolerance of both: dropped
};

class CaptureInstants {
 public:
  // The frame rate, fps_n / fps_d frames a second (fps_n 0 while unknown: then there is no grid;
  // see above). Instant k is at k / rate plus a phase, so that a rate such as 15/1 gives
  // exactly the frame times a source at that rate stamps (n / rate, rounded down to the ns).
  void set_rate(int fps_n, int fps_d);
  bool has_rate() const { return fps_n_ > 0; }
  // Forgets the instants (a flush): the next frame starts them again.
  void reset() {
    last_.reset();
    phase_ns_.reset();
    index_ = 0;
  }

  // The last instant given or given up, and the next one to give (once known).
  std::optional<std::uint64_t> last_ns() const { return last_; }
  std::optional<std::uint64_t> next_ns() const;

  // The fate of an input's frame at `time_ns`; `in_last`: the input took part in the last
  // instant (without a rate, only its frames at or before that instant are late).
  FrameFate fate(std::uint64_t time_ns, std::uint64_t tolerance_ns, bool in_last) const;

  // The fused frame the offered frames (those whose fate is kKeep) make: the next instant's, or
  // after a gap the nearest later one's (see above); nullopt when no input offers a frame.
  // Inputs whose frame belongs to a later instant are not members.
  std::optional<FrameSelection> select(std::span<const std::optional<std::uint64_t>> next_ns,
                                       std::uint64_t tolerance_ns) const;

  // `s` (from select()) was given: the next instant follows it. `next_ns` as given to select();
  // `inputs` counts the inputs that could have taken part.
  void given(const FrameSelection& s, std::span<const std::optional<std::uint64_t>> next_ns,
             std::size_t inputs);
  // The instants before `time_ns` (an instant that select() returned) are given up.
  void skip_to(std::uint64_t time_ns);

  // An input that starts a new stream (a cluster's sender restarted, counting its frames from 0
  // again) has its first frame at `first_ns`: what to add to its running times so that it joins
  // at the next instant. 0 when that frame would not be late (a sender on the rig's shared
  // clock stamps the current instants itself) or no instant is known yet.
  std::uint64_t rejoin_offset(std::uint64_t first_ns, std::uint64_t tolerance_ns) const;

 private:
  std::uint64_t frames_ns(std::uint64_t index) const;  // index / rate, rounded down
  std::uint64_t time_of(std::uint64_t index) const;    // the grid's instant `index`
  // The index of the instant nearest to `time_ns` on the grid of `phase_ns`.
  std::uint64_t index_near(std::uint64_t time_ns, std::int64_t phase_ns) const;
  // Places the next instant at `time_ns`: on the grid when it is an instant of it, else the grid
  // gets a new phase.
  void place_next(std::uint64_t time_ns);

  int fps_n_ = 0, fps_d_ = 1;
  std::optional<std::uint64_t> last_;
  std::optional<std::int64_t> phase_ns_;  // the grid: instant k at k / rate + phase
  std::uint64_t index_ = 0;               // the next instant's k
};

// Without instants: the earliest offered frame together with every frame within `tolerance_ns`
// after it; nullopt when no input offers a frame.
std::optional<FrameSelection> select_frame(std::span<const std::optional<std::uint64_t>> next_ns,
                                           std::uint64_t tolerance_ns);

}  // namespace ti::fusion
