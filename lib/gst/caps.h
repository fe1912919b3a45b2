// Caps for the project's media types, built from and parsed into plain structs.
//
// The cluster-shaped types (video/x-ti-cluster, video/x-ti-rgbd, video/x-ti-rgbd-rlez) carry the
// image size, frame rate, cluster id and the calibration of the cluster's four cameras as string
// fields (calibration_string.h), so nothing downstream needs the rig file. Parsing throws
// core::Error naming the field at fault.
//
// Thread-safety: free functions without shared state.
#pragma once

#include <gst/gst.h>

#include <optional>
#include <string>
#include <vector>

#include "core/rig.h"

namespace ti::gst {

struct Framerate {
  int num = 0, den = 1;  // 0/1 = variable or unknown
  friend bool operator==(const Framerate&, const Framerate&) = default;
};

struct ClusterStreamInfo {
  int width = 0, height = 0;
  Framerate framerate;
  // Cluster id and the four cameras' calibration. GUIDs and trigger settings stay in the rig file.
  core::Cluster cluster;
  // The rig's capture volume, when its rig file gives one (optional caps field `workspace`,
  // "xmin,ymin,zmin,xmax,ymax,zmax" in metres): tifuse crops to it by default.
  std::optional<core::Workspace> workspace = std::nullopt;
};

// `media_type` is kClusterMediaType, kRgbdMediaType or kRgbdRlezMediaType.
GstCaps* make_cluster_caps(const char* media_type, const ClusterStreamInfo& info);
// Throws core::Error when a field is missing, has the wrong type, or when a camera's calibrated
// image size disagrees with width x height.
ClusterStreamInfo parse_cluster_caps(const GstCaps* caps);

// The `workspace` field's text and back ("xmin,ymin,zmin,xmax,ymax,zmax", metres); parsing
// throws core::Error for anything else or a box that is empty on an axis.
std::string format_workspace(const core::Workspace& workspace);
core::Workspace parse_workspace(const std::string& text);

// `caps` with every structure renamed to `media_type` and all fields kept, intersected with
// `filter` when given: the transform_caps of an element between two cluster-shaped types.
GstCaps* cluster_caps_as(const GstCaps* caps, const char* media_type, GstCaps* filter);

// `caps` (taken) intersected with `filter` in the filter's order, as a caps query asks; `caps`
// themselves when `filter` is null.
GstCaps* filtered(GstCaps* caps, GstCaps* filter);

// `caps` (taken) with a copy of them at `width` x `height` first: what an input that prefers one
// image size answers a caps query with, so that an upstream scaler picks that size while any
// other still reaches the caps event (and the input's clear error).
GstCaps* prefer_size(GstCaps* caps, int width, int height);

// Caps that carry only a frame rate: application/x-ti-cloud, application/x-ti-skel.
GstCaps* make_framed_caps(const char* media_type, Framerate framerate);
// Framerate of fixed caps; 0/1 when the field is absent. Throws core::Error on a wrong type.
Framerate parse_framerate(const GstCaps* caps);

// The cameras that saw a cloud (each cluster's reference camera), in application/x-ti-cloud's
// optional `views` field: an array of calibration strings (docs/media-types.md). The tracker's
// free-space term needs them. Setting an empty list removes the field.
void set_cloud_views(GstCaps* caps, const std::vector<core::Camera>& views);
// The `views` of a cloud fused from `clusters`: their reference cameras, ordered by cluster id as
// the field has them (clusters of the same id in the order given).
void set_cluster_views(GstCaps* caps, std::vector<core::Cluster> clusters);
// The `views` of fixed caps; empty when the field is absent. Throws core::Error when it is not an
// array of strings or a calibration does not parse (naming the element at fault).
std::vector<core::Camera> parse_cloud_views(const GstCaps* caps);

// Name of the calibration field of a role: "calib-reference", ...
std::string calibration_field(core::CameraRole role);

}  // namespace ti::gst
