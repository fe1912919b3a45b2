#include "gst/studio_pose.h"

namespace ti::gst {

PoseSample studio_pose_sample(studio::StudioFrame&& frame,
                              std::shared_ptr<const core::Skeleton> skeleton,
                              std::shared_ptr<const std::vector<std::array<int, 3>>> triangles) {
  PoseSample pose;
  if (triangles) {
    auto surface = std::make_shared<TrueSurfaceSample>();
    surface->rgb = std::move(frame.lit.rgb);
    surface->positions = std::move(frame.posed.positions);
    surface->triangles = std::move(triangles);
    pose.surface = std::move(surface);
  }
  pose.t_s = frame.posed.t_s;
  pose.skeleton = std::move(skeleton);
  pose.pose = std::move(frame.posed.pose);
  pose.link_transforms = std::move(frame.posed.link_transforms);
  pose.joint_positions_m = std::move(frame.posed.joint_positions_m);
  return pose;
}

}  // namespace ti::gst
