// TiPoseMeta: the true skeleton pose of a frame, attached by tistudiosrc to every buffer.
//
// It carries the skeleton (names, parents, rest geometry; shared, not copied, between buffers),
// the pose (root position, local rotations), each link's rest -> posed transform and the posed
// joint positions, all in the world frame in metres (y up), the performance time and, when the
// source was asked for it, the performer's true surface (TrueSurfaceSample). GstMeta
// never leaves a process: ground truth for measurements inside one pipeline only.
//
// The meta has no tags, so it survives every transform that copies metadata; its transform
// function copies it on GST_META_TRANSFORM_IS_COPY.
//
// Thread-safety: a meta is immutable once attached; read it from any thread holding the buffer.
#pragma once

#include <gst/gst.h>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "core/skeleton.h"

namespace ti::gst {

// The performer's true surface at a frame, for measuring fidelity to the person (ticompare,
// docs/metrics.md): the posed mesh's vertices (world, metres), each vertex's lit colour (the
// albedo times the studio's light on it, 0..255, may exceed 255 before clamping) and the mesh's
// triangles (the same for every frame, shared).
struct TrueSurfaceSample {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<float, 3>> rgb;
  std::shared_ptr<const std::vector<std::array<int, 3>>> triangles;
};

struct PoseSample {
  double t_s = 0;  // performance time of the frame
  std::shared_ptr<const core::Skeleton> skeleton;
  core::Pose pose;
  std::vector<Eigen::Isometry3d> link_transforms;  // rest -> posed, per link
  std::vector<Eigen::Vector3d> joint_positions_m;  // per link
  // With tistudiosrc true-surface=true; otherwise null.
  std::shared_ptr<const TrueSurfaceSample> surface;
};

GType pose_meta_api_get_type();
const GstMetaInfo* pose_meta_get_info();

// Attaches a copy of `sample` to `buffer` (which must be writable).
void add_pose_meta(GstBuffer* buffer, PoseSample sample);
// The pose attached to `buffer`, or nullptr. Valid while the buffer is.
const PoseSample* get_pose_meta(GstBuffer* buffer);

}  // namespace ti::gst
