#include "skeleton_source.h"

#include <filesystem>

#include "caps.h"
#include "core/error.h"
#include "io/bvh.h"
#include "io/skeleton_file.h"
#include "pose_meta.h"
#include "skeleton/bvh_skeleton.h"

namespace ti::gst {
namespace {

// A skeleton path naming a BVH file (by its extension, any case).
bool is_bvh(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return g_ascii_strcasecmp(ext.c_str(), ".bvh") == 0;
}

}  // namespace

SkeletonFiles load_skeleton_files(const std::string& skeleton_path, const std::string& pose_path) {
  SkeletonFiles f;
  if (skeleton_path.empty()) {
    if (!pose_path.empty())
      throw core::Error(
          "initial-pose is set but skeleton is not: a pose file needs its skeleton file");
    return f;
  }
  f.bvh = is_bvh(skeleton_path);
  auto skeleton = std::make_shared<core::Skeleton>(
      f.bvh ? skeleton::skeleton_from_bvh(io::load_bvh(skeleton_path))
            : io::load_skeleton(skeleton_path));
  if (!pose_path.empty())
    f.pose = io::load_pose(pose_path, *skeleton);
  f.skeleton = std::move(skeleton);
  return f;
}

FirstPose first_pose(const SkeletonFiles& files, GstBuffer* buffer) {
  FirstPose first;
  if (files.skeleton && files.pose) {
    first.skeleton = files.skeleton;
    first.pose = *files.pose;
    return first;
  }
  const PoseSample* truth = get_pose_meta(buffer);
  if (!truth || !truth->skeleton)
    throw core::Error(
        "No skeleton to start from: set the skeleton and initial-pose properties "
        "(docs/skeleton-file.md), or feed clouds carrying the studio's pose meta (tistudiosrc)");
  first.skeleton = files.skeleton ? files.skeleton : truth->skeleton;
  if (*first.skeleton != *truth->skeleton)
    throw core::Error(
        "The skeleton file is not the skeleton of the stream's pose meta; set initial-pose as "
        "well");
  first.pose = truth->pose;
  return first;
}

StartAttempt try_first_pose(const SkeletonFiles& files, GstBuffer* buffer,
                            const core::PointCloud& cloud, StartMode mode,
                            skeleton::StartPose expect) {
  StartAttempt a;
  if (files.skeleton && files.pose) {
    a.first = first_pose(files, buffer);
    return a;
  }
  if (mode == StartMode::kAuto) {
    const PoseSample* truth = get_pose_meta(buffer);
    if (truth && truth->skeleton) {
      a.first = first_pose(files, buffer);
      return a;
    }
  }
  skeleton::CalibrationStartOptions options;
  options.pose = expect;
  a.fit = skeleton::fit_calibration_pose(cloud, options);
  if (!a.fit.confident) {
    a.reason = "waiting for the performer in " +
               std::string(expect == skeleton::StartPose::kT   ? "a T-pose"
                           : expect == skeleton::StartPose::kA ? "an A-pose"
                                                               : "a T-pose or an A-pose") +
               " (docs/tracking.md): " + a.fit.reason;
    return a;
  }
  FirstPose f;
  f.skeleton = std::make_shared<const core::Skeleton>(a.fit.skeleton);
  f.pose = a.fit.pose;
  f.measured = true;
  a.first = std::move(f);
  return a;
}

std::optional<FirstPose> first_pose_or_wait(GstElement* element, const char* message_name,
                                            StartWait& wait, const SkeletonFiles& files,
                                            GstBuffer* buffer, const core::PointCloud& cloud,
                                            double t_s, StartMode mode,
                                            skeleton::StartPose expect) {
  StartAttempt a = try_first_pose(files, buffer, cloud, mode, expect);
  if (!a.first) {
    ++wait.waited;
    if (t_s - wait.last_post_s >= 1.0 || t_s < wait.last_post_s) {
      wait.last_post_s = t_s;
      GST_INFO_OBJECT(element, "%s", a.reason.c_str());
      gst_element_post_message(
          element, gst_message_new_element(
                       GST_OBJECT(element),
                       gst_structure_new(message_name, "reason", G_TYPE_STRING, a.reason.c_str(),
                                         "frames", G_TYPE_UINT64, wait.waited, nullptr)));
    }
    return std::nullopt;
  }
  if (a.first->measured)
    GST_INFO_OBJECT(element,
                    "the performer in the %s after %" G_GUINT64_FORMAT
                    " frames: %.2f m tall, facing %.0f degrees, %.0f %% of the points explained",
                    skeleton::start_pose_name(a.fit.seen), wait.waited, a.fit.height_m,
                    a.fit.heading_deg, 100 * a.fit.explained);
  return a.first;
}

std::unique_ptr<skeleton::ArticulatedTracker> start_tracker(
    FirstPose& first, const core::PointCloud& cloud, double t_s, skeleton::TrackerOptions options,
    RadiiSource radii, bool bvh, const std::vector<core::Camera>& views) {
  options.measure_radii =
      !first.measured && (radii == RadiiSource::kMeasure || (radii == RadiiSource::kAuto && bvh));
  auto tracker = std::make_unique<skeleton::ArticulatedTracker>(*first.skeleton, options);
  tracker->set_views(views);
  tracker->initialise(cloud, first.pose, t_s);
  if (options.measure_radii)
    first.skeleton = std::make_shared<const core::Skeleton>(tracker->skeleton());
  return tracker;
}

bool take_cloud_views(GstElement* element, const GstCaps* caps, std::vector<core::Camera>& views,
                      skeleton::ArticulatedTracker* tracker) {
  try {
    views = parse_cloud_views(caps);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(element, CORE, NEGOTIATION, ("Bad input caps: %s", e.what()),
                      ("%" GST_PTR_FORMAT, caps));
    return false;
  }
  GST_INFO_OBJECT(element, "%zu views for the free-space term", views.size());
  if (tracker)
    tracker->set_views(views);
  return true;
}

}  // namespace ti::gst
