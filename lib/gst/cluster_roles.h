// The four images of a cluster stream (video/x-ti-cluster, docs/media-types.md), shared by the
// cluster elements and ClusterBufferView: pad names, raw video formats and bytes per pixel,
// indexed by CameraRole.
#pragma once

#include <gst/video/video.h>

#include <string>

#include "core/rig.h"

namespace ti::gst {

inline constexpr int kRoles = core::kCamerasPerCluster;

// The short pad-name suffixes: "ref", "second", "third", "colour".
inline constexpr const char* kPadSuffix[kRoles] = {"ref", "second", "third", "colour"};

inline bool is_colour(int role) {
  return role == static_cast<int>(core::CameraRole::kColour);
}
inline GstVideoFormat raw_format(int role) {
  return is_colour(role) ? GST_VIDEO_FORMAT_RGB : GST_VIDEO_FORMAT_GRAY8;
}
inline const char* raw_format_name(int role) {
  return is_colour(role) ? "RGB" : "GRAY8";
}
inline int bytes_per_pixel(int role) {
  return is_colour(role) ? 3 : 1;
}
inline std::string role_text(int role) {
  return std::string(core::role_name(core::kCameraRoles[role]));
}

}  // namespace ti::gst
