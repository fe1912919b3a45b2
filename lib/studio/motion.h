// A performance: the performer's pose as a function of time.
//
// Implementations: the procedural tai-chi form (tai_chi.h) and BVH playback (bvh.h). Poses are
// functions of time only, never of the order of calls, so that every cluster of the virtual rig
// renders the same pose for the same timestamp.
//
// Thread-safety: pose_at() is const and must be safe to call from several threads.
#pragma once

#include <optional>

#include "core/skeleton.h"

namespace ti::studio {

class Motion {
 public:
  virtual ~Motion() = default;
  // The pose at `t_s` seconds from the start of the performance (t_s >= 0). Past the end of a
  // finite performance, the last pose.
  virtual core::Pose pose_at(double t_s) const = 0;
  // Length of the performance in seconds; nullopt when it never ends.
  virtual std::optional<double> duration_s() const = 0;
};

}  // namespace ti::studio
