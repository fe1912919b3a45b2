// Matching the frames of a cluster's cameras by time: for one reference frame, which frame of
// another camera belongs with it.
//
// The rule: the frame whose running time is nearest to the reference frame's, if it lies within
// the tolerance; frames older than the reference frame minus the tolerance can never match a
// later reference frame either and are dropped. The caller (ti::gst::SlottedInput, for
// ticlustermux) keeps, per camera, one "held" frame taken from the camera's queue and can look at
// the next queued one; choose_step() says what to do with them. Calling it until it returns
// kMatch, kNoMatch or kWait visits each frame at most once, because frame times only grow.
//
// Times are running times in nanoseconds (GstClockTime values; no GStreamer types here).
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <optional>

namespace ti::capture {

struct TimedFrame {
  std::uint64_t time_ns = 0;                 // running time of the frame's start
  std::optional<std::uint64_t> duration_ns;  // when known: the next frame is no earlier
};

enum class MatchStep {
  kTakeNext,  // nothing is held: hold the next queued frame
  kDropHeld,  // the held frame is too old, or the next one is nearer: drop it
  kMatch,     // the held frame is the match
  kNoMatch,   // this camera has no frame for the reference frame (keep what is held)
  kWait,      // undecided until the camera's next frame arrives
};

// `more_may_come` is false at the end of the camera's stream and when the caller cannot wait any
// longer (a live timeout): then the best frame so far is taken, and kWait is never returned.
MatchStep choose_step(std::uint64_t reference_ns, std::uint64_t tolerance_ns,
                      const std::optional<TimedFrame>& held, const std::optional<TimedFrame>& next,
                      bool more_may_come);

// Distance |a - b| in nanoseconds.
inline std::uint64_t time_distance(std::uint64_t a, std::uint64_t b) {
  return a > b ? a - b : b - a;
}

}  // namespace ti::capture
