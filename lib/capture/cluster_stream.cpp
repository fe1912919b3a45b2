#include "capture/cluster_stream.h"

#include "core/error.h"

namespace ti::capture {

namespace {

std::string size_text(const core::Camera& camera) {
  return std::to_string(camera.width) + "x" + std::to_string(camera.height);
}

}  // namespace

core::Cluster stream_cluster(const core::Rig& rig, int id, const std::string& rig_path) {
  const core::Cluster* c = rig.find(id);
  if (!c) {
    std::string ids;
    for (const core::Cluster& k : rig.clusters)
      ids += (ids.empty() ? "" : ", ") + std::to_string(k.id);
    throw core::Error(rig_path + ": cluster " + std::to_string(id) +
                      " is not in the rig (its clusters: " + ids + ")");
  }
  const core::Camera& ref = c->camera(core::CameraRole::kReference);
  for (const core::CameraRole role : core::kCameraRoles) {
    const core::Camera& cam = c->camera(role);
    if (cam.width != ref.width || cam.height != ref.height)
      throw core::Error(rig_path + ": cluster " + std::to_string(c->id) +
                        ": a cluster stream has one image size, but the reference camera is "
                        "calibrated for " +
                        size_text(ref) + " and the " + std::string(core::role_name(role)) +
                        " camera for " + size_text(cam));
  }
  core::Cluster cluster = *c;
  cluster.guids = {};
  cluster.trigger.reset();
  return cluster;
}

}  // namespace ti::capture
