// The files a studio source reads when it starts, checked for the one cluster it renders: the
// rig it renders with, the rig whose calibration its caps carry (tistudiosrc's rig and
// calibration properties). Each throws core::Error with the message the element reports.
// Thread-safety: plain functions.
#pragma once

#include <optional>
#include <string>

#include "core/rig.h"

namespace ti::studio {

// The rig file at `path` when it exists (else nullopt): it must have `cluster`, with one image
// size for all four cameras.
std::optional<core::Rig> load_render_rig(const std::string& path, int cluster);

// The rig file at `path`, which must have `cluster`.
core::Rig load_calibration_rig(const std::string& path, int cluster);

// Throws unless the images of `cluster` in `calibration` (read from `path`) are width x height.
void check_calibration_size(const core::Rig& calibration, const std::string& path, int cluster,
                            int width, int height);

}  // namespace ti::studio
