#include "rig.h"

namespace ti::core {

namespace {

constexpr std::array<std::string_view, kCamerasPerCluster> kRoleNames = {"reference", "second",
                                                                         "third", "colour"};

}  // namespace

std::string_view role_name(CameraRole role) {
  return kRoleNames[static_cast<int>(role)];
}

std::optional<CameraRole> role_from_name(std::string_view name) {
  for (int i = 0; i < kCamerasPerCluster; ++i)
    if (kRoleNames[i] == name)
      return static_cast<CameraRole>(i);
  return std::nullopt;
}

const Cluster* Rig::find(int id) const {
  for (const Cluster& c : clusters)
    if (c.id == id)
      return &c;
  return nullptr;
}

}  // namespace ti::core
