#include "frame_matching.h"

namespace ti::capture {

MatchStep choose_step(std::uint64_t reference_ns, std::uint64_t tolerance_ns,
                      const std::optional<TimedFrame>& held, const std::optional<TimedFrame>& next,
                      bool more_may_come) {
  if (!held) {
    if (next)
      return MatchStep::kTakeNext;
    return more_may_come ? MatchStep::kWait : MatchStep::kNoMatch;
  }
  const std::uint64_t t = held->time_ns;
  if (t < reference_ns && reference_ns - t > tolerance_ns)
    return MatchStep::kDropHeld;  // too old for this and every later reference frame
  if (t > reference_ns && t - reference_ns > tolerance_ns)
    return MatchStep::kNoMatch;  // a later reference frame may want it
  const std::uint64_t distance = time_distance(t, reference_ns);
  if (next)
    return time_distance(next->time_ns, reference_ns) < distance ? MatchStep::kDropHeld
                                                                 : MatchStep::kMatch;
  // Nothing queued after the held frame: a later frame can only be nearer when the held frame
  // is earlier than the reference frame, and only if it can start before reference + distance.
  if (t >= reference_ns || !more_may_come)
    return MatchStep::kMatch;
  if (held->duration_ns && t + *held->duration_ns >= reference_ns + distance)
    return MatchStep::kMatch;
  return MatchStep::kWait;
}

}  // namespace ti::capture
