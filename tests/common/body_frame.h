// Frame k of the synthetic two-link body (common/cylinder_body.h) as a cloud buffer carrying its
// pose as a skeleton meta (what an upstream tiskeltrack attaches), at 15 frames/s: the input of
// the skeleton codec's element tests.
#pragma once

#include <gst/gst.h>

#include <memory>
#include <utility>

#include "common/cylinder_body.h"
#include "gst/cloud_buffer.h"
#include "gst/skeleton_meta.h"

namespace ti::test {

inline GstBuffer* body_frame(const CylinderBody& body, int k) {
  const core::Pose pose = moved_pose(body.skeleton, 0.05 * k);
  const auto t = core::forward_kinematics(body.skeleton, pose);
  GstBuffer* b =
      gst::cloud_to_buffer(CylinderBody::move(body.rest(0.001 * (k % 5)), t, body.trunk_points()));
  gst::SkeletonFit fit;
  fit.skeleton = std::make_shared<const core::Skeleton>(body.skeleton);
  fit.pose = pose;
  fit.link_transforms = t;
  fit.joint_positions_m = core::joint_positions(body.skeleton, t);
  fit.state = "tracking";
  gst::add_skeleton_meta(b, std::move(fit));
  GST_BUFFER_PTS(b) = GST_BUFFER_DTS(b) = guint64(k) * GST_SECOND / 15;
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

}  // namespace ti::test
