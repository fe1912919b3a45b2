// The camera rig: clusters of three monochrome cameras (a stereo triplet) and one colour camera,
// and its YAML file (read and written with cv::FileStorage; format in docs/rig-file.md).
//
// load_rig() refuses a broken file (missing field, wrong type or size, a rotation that is not a
// rotation, duplicate cluster id or camera role) with an Error naming the file and the field,
// e.g. "studio.yaml: clusters[2].cameras[1].rotation: not a rotation (...)".
//
// Thread-safety: value types and free functions without shared state.
#pragma once

#include <array>
#include <filesystem>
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

struct Rig {
  std::vector<Cluster> clusters;

  // nullptr when no cluster has this id.
  const Cluster* find(int id) const;
  friend bool operator==(const Rig&, const Rig&) = default;
};

inline constexpr int kRigFileVersion = 1;

// Reads and validates a rig file. Throws Error naming `path` and the field.
Rig load_rig(const std::filesystem::path& path);
// Writes `rig` (validated first). Throws Error when the rig is invalid or the file cannot be
// written.
void save_rig(const Rig& rig, const std::filesystem::path& path);

// The same from and to text; `name` stands for the file name in error messages.
Rig parse_rig(const std::string& yaml_text, std::string_view name);
std::string rig_to_yaml(const Rig& rig);

// Throws Error naming `name` and the field when the rig breaks a rule of the file format.
void validate_rig(const Rig& rig, std::string_view name);

}  // namespace ti::core
