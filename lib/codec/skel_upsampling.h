// The skeleton decoder's points (internal to lib/codec; skel_codec.h, "The decoder's points"):
// every cell the running state shows becomes upsample x upsample points spread over the cell,
// placed at their angle and height at a radius blended (bilinearly) from the neighbouring shown
// cells whose radius is within the blend limit of the cell's (SkelDecoderOptions), coloured
// alike, and moved by the cell's link's motion.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/point_cloud.h"
#include "skel_decoder.h"
#include "skel_model.h"

namespace ti::codec {

// Buffers kept from frame to frame.
struct ReconstructScratch {
  std::vector<float> radius_m;  // per fine atlas pixel, of the frame
  // Reconstruction, per link or row: sub-column directions, the shown columns of a row, three
  // rows of radius and colour, and each sub-cell's points for the row.
  std::vector<float> dirs, rows, near, sub_radius;
  std::vector<int> shown;
  std::vector<std::int32_t> sub_rgb;
};

// The points of model `m`'s shown cells, its links at `transforms` (rest -> posed), into
// `cloud`; `cpu_ms` gets the calling thread's CPU time it took.
void reconstruct(const SkelModel& m, const SkelDecoderOptions& options,
                 const std::vector<Eigen::Isometry3d>& transforms, ReconstructScratch& s,
                 core::PointCloud& cloud, double& cpu_ms);

}  // namespace ti::codec
