// The JSON skeleton file and pose file (docs/skeleton-file.md): how a real capture tells the
// tracker the performer's skeleton (links with joints, tips and radii, rest pose) and the pose in
// the first frame. Read and written with cv::FileStorage.
//
// A broken file is refused with an Error naming the file and the field, e.g.
// "actor.json: links[3].parent: 'spine2' is not an earlier link".
//
// Thread-safety: free functions without shared state.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/skeleton.h"

namespace ti::io {

inline constexpr int kSkeletonFileVersion = 1;
inline constexpr int kPoseFileVersion = 1;

// `name` names the document in errors (usually its path).
core::Skeleton parse_skeleton_json(const std::string& text, std::string_view name);
core::Skeleton load_skeleton(const std::filesystem::path& path);
// Numbers are written with 17 significant digits, so a skeleton reads back exactly.
std::string write_skeleton_json(const core::Skeleton& skeleton);

// The pose of `skeleton`: the root joint's position and, per link, its rotation relative to its
// parent as a unit quaternion [w, x, y, z]. Links the file leaves out keep the rest rotation.
core::Pose parse_pose_json(const std::string& text, std::string_view name,
                           const core::Skeleton& skeleton);
core::Pose load_pose(const std::filesystem::path& path, const core::Skeleton& skeleton);
std::string write_pose_json(const core::Skeleton& skeleton, const core::Pose& pose);

}  // namespace ti::io
