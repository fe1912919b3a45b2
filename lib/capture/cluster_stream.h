// The calibration a cluster stream (video/x-ti-cluster, docs/media-types.md) carries: one cluster
// of a rig, whose four cameras share one image size, without what only the capture hardware needs
// (GUIDs, trigger). ticlustermux takes it from its rig file.
// Thread-safety: a pure function.
#pragma once

#include <string>

#include "core/rig.h"

namespace ti::capture {

// Cluster `id` of `rig` (read from `rig_path`) with its GUIDs and trigger cleared. Throws
// core::Error naming the file and the cluster when the rig has no such cluster (the message lists
// those it has) or its cameras are calibrated for different image sizes.
core::Cluster stream_cluster(const core::Rig& rig, int id, const std::string& rig_path);

}  // namespace ti::capture
