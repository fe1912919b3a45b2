// The procedural default performance: a slow, tai-chi-like form using the whole body.
//
// A 30-second form repeats: "commencement" (both arms float up to shoulder height and sink),
// "cloud hands" (the arms sweep across in front of the torso in turn, crossing, while the waist
// turns and the weight shifts from leg to leg) and "single whip" (arms open to the sides). The
// knees bend and straighten, the pelvis sways over planted feet (two-bone leg IK keeps the feet on
// the floor), the head follows the leading hand, and the whole performer turns about the vertical
// axis through 360 degrees every `turn_period_s` seconds.
//
// Thread-safety: immutable; pose_at() is const and reentrant.
#pragma once

#include "core/skeleton.h"
#include "motion.h"

namespace ti::studio {

struct TaiChiOptions {
  double turn_period_s = 36.0;  // one full turn about the vertical axis
  double speed = 1.0;           // tempo multiplier
};

class TaiChiMotion final : public Motion {
 public:
  // `skeleton` must have the links of performer_skeleton(); throws core::Error otherwise.
  explicit TaiChiMotion(core::Skeleton skeleton, TaiChiOptions options = {});
  core::Pose pose_at(double t_s) const override;
  std::optional<double> duration_s() const override { return std::nullopt; }

 private:
  core::Skeleton skeleton_;
  TaiChiOptions options_;
  struct Indices {
    int pelvis, spine, chest, neck, head;
    int upper_arm[2], forearm[2], hand[2], thigh[2], shin[2], foot[2];
  } ix_;
};

}  // namespace ti::studio
