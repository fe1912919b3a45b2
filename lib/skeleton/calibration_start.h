// Starting without a known pose: the skeleton and its first pose measured from a cloud of the
// performer standing in a calibration pose (docs/tracking.md, "Starting without a known pose"),
// as motion-capture systems start: upright on the floor (y = 0, y up), legs straight, arms out
// sideways, horizontal (T-pose) or about 45 degrees down (A-pose).
//
// Method
// 1. Height: the top of the cloud (a high percentile of y, so that a few stray points do not
//    count); the body's vertical axis: the median of the points at hip height.
// 2. Left-right: the main horizontal axis of the points between hip and head height (the arms
//    and shoulders are wider than the body is deep); front and back: the feet reach forward of
//    the shins.
// 3. Each arm: the points beyond the torso's side, and the line through the shoulder (placed
//    by the template's proportions) that fits them best: its angle below the horizontal tells a
//    T-pose from an A-pose, its reach the arm's length. Each leg the same from the hip down to
//    the ankle (at the template's height).
// 4. The skeleton: a template of average adult proportions (the project's 17 links: pelvis,
//    spine, chest, neck, head, upper_arm, forearm, hand, thigh, shin, foot on each side; segment
//    lengths as fractions of the height after Drillis and Contini, as tabulated by Winter),
//    scaled to the height, each arm's and leg's segments scaled to its measured length (the
//    elbow, wrist and knee where the template puts them between the measured ends: a straight
//    limb does not show them; the narrowest place of the arm as the wrist was tried and found
//    it on one body, not on the other), in the measured posture; its rest pose is that posture
//    facing +z at the origin, and the first pose places and turns it where the performer stands.
// 5. The radii measured from the cloud (radii.h); the fit is confident when the share of points
//    the links explain (segmentation.h) reaches min_explained and both sides agree.
//
// Thread-safety: a free function without shared state.
#pragma once

#include <string>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "radii.h"
#include "segmentation.h"

namespace ti::skeleton {

enum class StartPose { kAny, kT, kA };
const char* start_pose_name(StartPose pose);  // "any", "t-pose", "a-pose"

struct CalibrationStartOptions {
  StartPose pose = StartPose::kAny;  // the calibration pose to expect
  double min_height_m = 1.0, max_height_m = 2.3;
  double min_explained = 0.9;        // share of the points within the links' reach
  double max_side_difference = 0.1;  // relative difference of the two arms' and legs' lengths
  SegmentationOptions segmentation;
  RadiusOptions radii;
};

struct CalibrationStart {
  bool confident = false;
  std::string reason;  // when not confident: why, for the user ("arms 70 degrees down: ...")
  core::Skeleton skeleton;
  core::Pose pose;
  StartPose seen = StartPose::kAny;  // the pose recognised
  double height_m = 0;
  double heading_deg = 0;            // the performer's facing, from +z towards +x
  double arm_angle_deg[2] = {0, 0};  // below the horizontal, left and right
  double explained = 0;              // share of points the links explain
};

// Never throws for a cloud that shows no performer in a calibration pose: `confident` is false
// and `reason` says why. Throws core::Error for options out of range.
CalibrationStart fit_calibration_pose(const core::PointCloud& cloud,
                                      const CalibrationStartOptions& options = {});

}  // namespace ti::skeleton
