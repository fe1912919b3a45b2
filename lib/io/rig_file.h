// The rig file: a core::Rig as YAML (read and written with cv::FileStorage; format in
// docs/rig-file.md).
//
// load_rig() refuses a broken file (missing field, wrong type or size, a rotation that is not a
// rotation, duplicate cluster id or camera role) with an Error naming the file and the field,
// e.g. "studio.yaml: clusters[2].cameras[1].rotation: not a rotation (...)".
//
// Thread-safety: free functions without shared state.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/rig.h"

namespace ti::io {

inline constexpr int kRigFileVersion = 1;

// Reads and validates a rig file. Throws Error naming `path` and the field.
core::Rig load_rig(const std::filesystem::path& path);
// Writes `rig` (validated first). Throws Error when the rig is invalid or the file cannot be
// written.
void save_rig(const core::Rig& rig, const std::filesystem::path& path);

// The same from and to text; `name` stands for the file name in error messages.
core::Rig parse_rig(const std::string& yaml_text, std::string_view name);
std::string rig_to_yaml(const core::Rig& rig);

// Throws Error naming `name` and the field when the rig breaks a rule of the file format.
void validate_rig(const core::Rig& rig, std::string_view name);

}  // namespace ti::io
