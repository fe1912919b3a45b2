#include "gst/studio_pose.h"

namespace ti::gst {

PoseSample pose_sample(studio::PosedBody&& posed, std::vector<std::array<float, 3>>&& rgb,
                       std::shared_ptr<const core::Skeleton> skeleton,
                       std::shared_ptr<const std::vector<std::array<int, 3>>> triangles) {
  PoseSample pose;
  if (triangles) {
    auto surface = std::make_shared<TrueSurfaceSample>();
    surface->rgb = std::move(rgb);
    surface->positions = std::move(posed.positions);
    surface->triangles = std::move(triangles);
    pose.surface = std::move(surface);
  }
  pose.t_s = posed.t_s;
  pose.skeleton = std::move(skeleton);
  pose.pose = std::move(posed.pose);
  pose.link_transforms = std::move(posed.link_transforms);
  pose.joint_positions_m = std::move(posed.joint_positions_m);
  return pose;
}

PoseSample studio_pose_sample(studio::StudioFrame&& frame,
                              std::shared_ptr<const core::Skeleton> skeleton,
                              std::shared_ptr<const std::vector<std::array<int, 3>>> triangles) {
  return pose_sample(std::move(frame.posed), std::move(frame.lit.rgb), std::move(skeleton),
                     std::move(triangles));
}

}  // namespace ti::gst
