// The skeleton codec's model (skel_codec.h): what both ends hold after a key frame, built
// identically from the key frame's bytes, and the running state every delta frame moves.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/skeleton.h"
#include "link_grid.h"

namespace ti::codec {

inline constexpr double kRadiusStep = 1e-4;  // metres per unit of a model radius

// The model both ends hold after a key frame (built identically from the key frame's bytes).
struct SkelModel {
  std::shared_ptr<const core::Skeleton> skeleton;
  std::uint32_t key_frame = 0;  // its frame number
  std::vector<LinkFrame> frames;
  std::vector<GridShape> shapes;
  AtlasLayout atlas;
  std::vector<std::uint16_t> radius_base;  // per link, kRadiusStep units: radius code 128
  std::vector<std::uint8_t> occupied;      // per atlas pixel: a cell of the model's surface
  std::size_t cells = 0;                   // of the model's surface
  // The running state (identical at both ends): the model after a key frame; each delta frame
  // with residuals adds them to every cell and says which cells are shown.
  std::vector<std::uint16_t> state_radius;  // per atlas pixel, kRadiusStep units (the key
                                            // frame's, empty cells included, at first)
  std::vector<std::uint8_t> state_colour;   // R, G and B planes of the atlas (the decoded key
                                            // frame's at first)
  std::vector<std::uint8_t> on;             // per atlas pixel: shown in the last frame
  int blocks_level = 0;                     // the last delta frame's occupancy level (0: none)
  std::vector<std::uint8_t> blocks;         // ... and its blocks, in link order
};

}  // namespace ti::codec
