// The calibration pose a performer takes before a session (docs/tracking.md, "Starting without a
// known pose"), as motion-capture systems ask: standing straight, legs straight down, arms out
// sideways, horizontal (T-pose) or 45 degrees down (A-pose), palms down, facing the way the
// performance starts; and a motion that holds it, then moves into the performance.
//
// Thread-safety: pure functions; CalibrationLeadIn is immutable.
#pragma once

#include <memory>
#include <optional>
#include <string_view>

#include "core/skeleton.h"
#include "motion.h"

namespace ti::studio {

enum class CalibrationPose { kNone, kT, kA };

// "none", "t-pose", "a-pose"; nullopt for another name.
std::optional<CalibrationPose> calibration_pose_from_name(std::string_view name);
std::string_view calibration_pose_name(CalibrationPose pose);

// The pose of `skeleton` (the studio's link names: upper_arm_l, forearm_l, hand_l, thigh_l, ...)
// in `pose`, with the root's position and heading (the rotation about the vertical) of `from`.
// kNone gives `from`. Throws core::Error when a limb link is missing.
core::Pose calibration_pose(const core::Skeleton& skeleton, CalibrationPose pose,
                            const core::Pose& from);

// `motion` preceded by the calibration pose: held for hold_s, then blended into the motion's
// first pose over blend_s, then the motion (shifted by hold_s + blend_s).
class CalibrationLeadIn : public Motion {
 public:
  CalibrationLeadIn(const core::Skeleton& skeleton, CalibrationPose pose,
                    std::shared_ptr<const Motion> motion, double hold_s = 1.5,
                    double blend_s = 1.0);
  core::Pose pose_at(double t_s) const override;
  std::optional<double> duration_s() const override;
  double lead_s() const { return hold_s_ + blend_s_; }

 private:
  std::shared_ptr<const Motion> motion_;
  core::Pose start_, first_;
  double hold_s_, blend_s_;
};

}  // namespace ti::studio
