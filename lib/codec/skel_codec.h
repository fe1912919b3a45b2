// The skeleton codec: a point cloud of a performer as the motion of an articulated skeleton plus
// per-link residual maps (after Lien, Kurillo and Bajcsy). Bitstream: docs/bitstream.md; the
// grids and their atlas: link_grid.h; the frame header and pose coding: skel_bitstream.h.
//
// Key frame (self-contained): the skeleton (topology, rest geometry, radii), the pose, and the
// model: every link's points carried back to the rest pose (segmentation.h) and resampled on the
// link's cylindrical grid, each cell holding the mean radius (PNG, 16 bits, 0.1 mm, 0 = empty)
// and mean colour (JPEG) of its points.
//
// Both ends keep a state per cell (SkelModel): after a key frame the model, its empty cells
// predicted from their nearest filled neighbour (link_grid.h, fill_empty_cells), so newly seen
// surface costs residuals only.
//
// Delta frame: the pose, predicted from the frames before; and at residual level x > 0, the new
// cloud resampled on the same grids (after undoing each link's motion), minus the state, at x %
// of the cells: a coarse cell holds the mean radius residual (PNG, 8 bits, steps of depth_step,
// offset 128) and mean colour residual (JPEG, offset 128) of the fine cells it covers that hold
// new points, which both ends then add to the state; a mask (deflated bits) says which occupancy
// blocks changed from the last frame's. At level 0 a delta frame is the pose alone.
//
// The decoder's points are the cells shown, each placed at its centre angle and height at the
// state's radius, and moved by its link's motion (spread over upsample x upsample points).
//
// The encoder works closed-loop: it resamples each frame with the pose the decoder will rebuild
// (quantised) against the state the decoder holds (the decoded JPEG), so errors never accumulate.
//
// Thread-safety: one SkelEncoder / SkelDecoder per stream; not reentrant.
//
// The parts: the model and its running state (skel_model.h), the encoder (skel_encoder.h), the
// decoder (skel_decoder.h) and its upsampling of the cells into points (skel_upsampling.h).
#pragma once

#include <cstddef>

#include "skel_decoder.h"
#include "skel_encoder.h"
#include "skel_model.h"

namespace ti::codec {

// The raw size of a cloud as the design counts it: 15 bytes per point (float32 x, y, z and
// uint8 r, g, b).
inline std::size_t raw_cloud_bytes(std::size_t points) {
  return 15 * points;
}

}  // namespace ti::codec
