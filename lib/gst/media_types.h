// Names of the project's media types and their pad-template caps (fields: docs/media-types.md).
#pragma once

namespace ti::gst {

inline constexpr const char* kClusterMediaType = "video/x-ti-cluster";
inline constexpr const char* kRgbdMediaType = "video/x-ti-rgbd";
inline constexpr const char* kRgbdRlezMediaType = "video/x-ti-rgbd-rlez";
inline constexpr const char* kCloudMediaType = "application/x-ti-cloud";
inline constexpr const char* kSkelMediaType = "application/x-ti-skel";
inline constexpr const char* kPlyMediaType = "application/x-ply";
inline constexpr const char* kSkelRtpEncodingName = "X-TI-SKEL";

// Caps field names shared by the cluster-shaped types (cluster, rgbd, rgbd-rlez).
inline constexpr const char* kFieldCluster = "cluster";
// The rig's capture volume (optional): "xmin,ymin,zmin,xmax,ymax,zmax" in metres.
inline constexpr const char* kFieldWorkspace = "workspace";
inline constexpr const char* kFieldCalibPrefix = "calib-";  // + role name, e.g. "calib-reference"

// Pad-template caps.
inline constexpr const char* kClusterTemplateCaps =
    "video/x-ti-cluster, width=(int)[1, 65535], height=(int)[1, 65535], "
    "framerate=(fraction)[0/1, 2147483647/1], cluster=(int)[0, 255]";
inline constexpr const char* kRgbdTemplateCaps =
    "video/x-ti-rgbd, width=(int)[1, 65535], height=(int)[1, 65535], "
    "framerate=(fraction)[0/1, 2147483647/1], cluster=(int)[0, 255]";
inline constexpr const char* kRgbdRlezTemplateCaps =
    "video/x-ti-rgbd-rlez, width=(int)[1, 65535], height=(int)[1, 65535], "
    "framerate=(fraction)[0/1, 2147483647/1], cluster=(int)[0, 255]";
inline constexpr const char* kCloudTemplateCaps =
    "application/x-ti-cloud";  // optional framerate field
inline constexpr const char* kSkelTemplateCaps =
    "application/x-ti-skel";  // optional framerate field
inline constexpr const char* kPlyTemplateCaps = "application/x-ply";

}  // namespace ti::gst
