// Where the skeleton elements (tiskeltrack, tiskelenc) get the skeleton and its pose in the first
// frame: the skeleton and initial-pose files (docs/skeleton-file.md; the skeleton may be a BVH
// file's hierarchy); when those are not set, the first buffer's TiPoseMeta (tistudiosrc's true
// pose); and when there is none (a real rig), or when asked to (StartMode::kCalibrationPose),
// the performer's calibration pose measured from the cloud (skeleton/calibration_start.h),
// frame after frame until the fit is confident. Also the tracker they both build from that.
// Thread-safety: free functions without shared state.
#pragma once

#include <gst/gst.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/skeleton.h"
#include "skeleton/calibration_start.h"
#include "skeleton/tracker.h"

namespace ti::gst {

struct SkeletonFiles {
  std::shared_ptr<const core::Skeleton> skeleton;  // null when no skeleton file is set
  std::optional<core::Pose> pose;                  // the initial-pose file's
  bool bvh = false;                                // the skeleton came from a BVH file
};

// Reads the files (either path may be empty). Throws core::Error naming the file and the
// problem, and when a pose file is given without its skeleton file.
SkeletonFiles load_skeleton_files(const std::string& skeleton_path, const std::string& pose_path);

struct FirstPose {
  std::shared_ptr<const core::Skeleton> skeleton;
  core::Pose pose;
  bool measured = false;  // from the calibration pose (its radii are measured already)
};

// auto: the files, else the pose meta, else the calibration pose; calibration-pose: the files,
// else the calibration pose (the pose meta is not looked at: the studio used as a real rig).
enum class StartMode { kAuto, kCalibrationPose };  // TiStartMode's values (the plugins)

struct StartAttempt {
  std::optional<FirstPose> first;  // nullopt: not yet
  std::string reason;              // then why, for the user
  skeleton::CalibrationStart fit;  // the calibration-pose fit, when one was tried
};

// This frame's try at the first pose. Throws core::Error as first_pose() does when the files
// disagree with the pose meta.
StartAttempt try_first_pose(const SkeletonFiles& files, GstBuffer* buffer,
                            const core::PointCloud& cloud, StartMode mode,
                            skeleton::StartPose expect);

// The skeleton and its pose in `buffer`, the first frame: from the files when both are set,
// otherwise from the buffer's TiPoseMeta (whose skeleton must then be the file's, if one is
// set). Throws core::Error with a message for the user when neither says.
FirstPose first_pose(const SkeletonFiles& files, GstBuffer* buffer);

// Where the links' radii come from.
enum class RadiiSource { kAuto, kSkeleton, kMeasure };

// A tracker for `first`, initialised on `cloud` at t_s, measuring the radii when asked (kAuto:
// for a BVH skeleton, which has none), with the cameras that saw the clouds (`views`, from the
// caps: parse_cloud_views; none without them) for its free-space term. `first.skeleton` becomes
// the tracker's (with the measured radii). Throws core::Error.
// A skeleton element's wait for its first pose: frames dropped so far, and the stream time of the
// last waiting message.
struct StartWait {
  guint64 waited = 0;
  double last_post_s = -1e9;
};

// try_first_pose() for a skeleton element (tiskeltrack, tiskelenc). While there is no first pose
// it counts the frame as dropped and, at most once a second of stream time, posts an element
// message `message_name` (fields `reason`, `frames`) on `element`; once there is one measured
// from the calibration pose, it logs what was found. Throws core::Error as try_first_pose().
std::optional<FirstPose> first_pose_or_wait(GstElement* element, const char* message_name,
                                            StartWait& wait, const SkeletonFiles& files,
                                            GstBuffer* buffer, const core::PointCloud& cloud,
                                            double t_s, StartMode mode, skeleton::StartPose expect);

std::unique_ptr<skeleton::ArticulatedTracker> start_tracker(
    FirstPose& first, const core::PointCloud& cloud, double t_s, skeleton::TrackerOptions options,
    RadiiSource radii, bool bvh, const std::vector<core::Camera>& views = {});
// The same, with the radii measured when asked (kMeasure), or for a BVH skeleton (kAuto), unless
// `first` came from the calibration pose (measured already).

// The cameras of a cloud stream's caps (`views`, parse_cloud_views) into `views`, and into
// `tracker` when there is one already: what tiskeltrack and tiskelenc do with new input caps.
// Malformed views post a GST_ELEMENT_ERROR on `element` naming the problem and return false.
bool take_cloud_views(GstElement* element, const GstCaps* caps, std::vector<core::Camera>& views,
                      skeleton::ArticulatedTracker* tracker);

}  // namespace ti::gst
