// TiSkeletonMeta: the skeleton fitted to a cloud buffer by tiskeltrack.
//
// It carries the skeleton (shared between buffers), the fitted pose, each link's rest -> posed
// transform and the posed joint positions (world frame, metres, y up), the tracking state and fit
// figures, and optionally the per-point segmentation: for every point of the buffer's cloud, the
// link it belongs to (-1: none). The segmentation describes this buffer's points only: a consumer
// must check that its size is the cloud's (an element that changes the points and copies metas
// would otherwise hand it stale labels). Like TiPoseMeta (the studio's true pose, which may sit on
// the same buffer) it has no tags and never leaves a process.
//
// Thread-safety: a meta is immutable once attached; read it from any thread holding the buffer.
#pragma once

#include <gst/gst.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/skeleton.h"

namespace ti::gst {

struct SkeletonFit {
  std::shared_ptr<const core::Skeleton> skeleton;
  core::Pose pose;
  std::vector<Eigen::Isometry3d> link_transforms;          // rest -> posed, per link
  std::vector<Eigen::Vector3d> joint_positions_m;          // per link
  std::string state;                                       // "tracking", "lost" or "recovered"
  double matched_fraction = 0;                             // of the fitted points
  double rms_m = 0;                                        // RMS point-to-plane residual
  std::shared_ptr<const std::vector<std::int8_t>> labels;  // per point, or null
};

GType skeleton_meta_api_get_type();
const GstMetaInfo* skeleton_meta_get_info();

// Attaches `fit` to `buffer` (which must be writable).
void add_skeleton_meta(GstBuffer* buffer, SkeletonFit fit);
// The fit attached to `buffer`, or nullptr. Valid while the buffer is.
const SkeletonFit* get_skeleton_meta(GstBuffer* buffer);

}  // namespace ti::gst
