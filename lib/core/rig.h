// The camera rig: clusters of three monochrome cameras (a stereo triplet) and one colour camera.
// Its YAML file is read and written by io/rig_file.h, whose validate_rig() checks a rig against
// the file's rules.
//
// Thread-safety: value types and free functions without shared state.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "camera.h"

namespace ti::core {

enum class CameraRole : int { kReference = 0, kSecond = 1, kThird = 2, kColour = 3 };
inline constexpr int kCamerasPerCluster = 4;
inline constexpr std::array<CameraRole, kCamerasPerCluster> kCameraRoles = {
    CameraRole::kReference, CameraRole::kSecond, CameraRole::kThird, CameraRole::kColour};

// "reference", "second", "third", "colour".
std::string_view role_name(CameraRole role);
std::optional<CameraRole> role_from_name(std::string_view name);

// IIDC (1394) trigger settings of a real cluster; absent for virtual rigs.
struct Trigger {
  int mode = 0;    // IIDC trigger mode 0..15
  int source = 0;  // IIDC trigger source 0..3
  friend bool operator==(const Trigger&, const Trigger&) = default;
};

struct Cluster {
  int id = 0;
  std::array<Camera, kCamerasPerCluster> cameras;     // indexed by CameraRole
  std::array<std::string, kCamerasPerCluster> guids;  // hardware GUIDs; empty for virtual cameras
  std::optional<Trigger> trigger;

  Camera& camera(CameraRole role) { return cameras[static_cast<int>(role)]; }
  const Camera& camera(CameraRole role) const { return cameras[static_cast<int>(role)]; }
  friend bool operator==(const Cluster&, const Cluster&) = default;
};

// The box the person is captured in (world frame, metres): fusion crops every cloud to it.
// A property of the room, not of a cluster, so it lives in the rig.
struct Workspace {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero(), max_m = Eigen::Vector3d::Zero();
  friend bool operator==(const Workspace&, const Workspace&) = default;
};

struct Rig {
  std::vector<Cluster> clusters;
  std::optional<Workspace> workspace = std::nullopt;  // none: the rig file names no capture volume

  // nullptr when no cluster has this id.
  const Cluster* find(int id) const;
  friend bool operator==(const Rig&, const Rig&) = default;
};

}  // namespace ti::core
