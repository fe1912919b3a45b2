// The pose meta's sample (pose_meta.h) of a frame the synthetic studio rendered (lib/studio): the
// bridge between the studio's frame and the meta tistudiosrc attaches to it.
// Thread-safety: a plain function.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "core/skeleton.h"
#include "gst/pose_meta.h"
#include "studio/studio.h"

namespace ti::gst {

// The true pose of `posed` (the performer at its performance time), of `skeleton` (may be null);
// with `triangles` (the body's, shared between frames) also the performer's true surface: the
// posed mesh and `rgb`, its colours under the studio's lights. Takes the pose, mesh and colours.
PoseSample pose_sample(studio::PosedBody&& posed, std::vector<std::array<float, 3>>&& rgb,
                       std::shared_ptr<const core::Skeleton> skeleton,
                       std::shared_ptr<const std::vector<std::array<int, 3>>> triangles);

// The same of a frame of the performer (Studio::render), with the colours it was lit with.
PoseSample studio_pose_sample(studio::StudioFrame&& frame,
                              std::shared_ptr<const core::Skeleton> skeleton,
                              std::shared_ptr<const std::vector<std::array<int, 3>>> triangles);

}  // namespace ti::gst
