// The skeleton codec's model state as both ends move it (internal to lib/codec: the encoder,
// the decoder and the reconstruction share it; skel_model.cpp). Every function here is
// deterministic integer arithmetic, so that the two ends' states stay identical.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "byte_io.h"
#include "link_grid.h"
#include "skel_model.h"

namespace ti::codec {

constexpr std::size_t kMaxAtlasPixels = 16u << 20;
// Cells of all grids together (a performer needs about 150,000): bounds what a frame can make the
// decoder allocate.
constexpr std::size_t kMaxGridCells = 1u << 20;
constexpr std::uint8_t kResidualZero = 128;

// Fine-to-coarse cell maps of the grids at one residual level, and the coarse grids' atlas.
struct LevelMap {
  int level = 0;
  AtlasLayout atlas;
  std::vector<std::vector<int>> cols, rows;  // per link: fine column / row -> coarse
  std::vector<std::size_t> block_start;      // per link: its first coarse cell in link order
  std::vector<int> block_width;              // per link: coarse columns
  std::size_t blocks = 0;                    // coarse cells of all links
  std::vector<std::uint8_t> model_any;       // per block: some cell of it is filled in the model

  // Index in link order of the coarse cell holding fine cell (i, j) of link l.
  std::size_t block(std::size_t l, int i, int j) const {
    return block_start[l] + std::size_t(rows[l][std::size_t(j)]) * std::size_t(block_width[l]) +
           std::size_t(cols[l][std::size_t(i)]);
  }
};

inline std::size_t pixel(const AtlasBox& b, int width, int i, int j) {
  return (std::size_t(b.y) + std::size_t(j)) * std::size_t(width) + std::size_t(b.x) +
         std::size_t(i);
}

LevelMap make_level_map(const SkelModel& m, int level);

// The model's state once its occupancy (m.occupied), radius (m.state_radius) and interleaved
// colour (m.state_colour) are decoded (both ends).
void finish_model(SkelModel& m);

// The atlas pixels that are grid cells (1) and those that are padding or no grid (0).
std::vector<std::uint8_t> grid_cells(const SkelModel& m);

// The state radius of every grid cell from the decoded radius image's codes (both ends).
void set_model_radius(SkelModel& m, std::span<const std::uint8_t> codes, int step);

// The blocks the last delta frame said were filled, or the model's when it had none at `level`
// (the prediction of this frame's blocks).
std::vector<std::uint8_t> previous_blocks(const SkelModel& m, const LevelMap& om);

// A frame's occupancy: a cell is shown when its block is filled now and the cell is filled in
// the model, or the model has nothing in that block (newly seen surface).
void apply_occupancy(SkelModel& m, const LevelMap& om, std::vector<std::uint8_t> now);

// Adds a frame's residual maps (at `lm`'s grid, offset 128) to every cell of the state. Each
// coarse row is spread over a fine row once (fine rows of the same coarse row reuse it), and
// the sums are plain loops over the row.
void apply_residuals(SkelModel& m, const LevelMap& lm, std::span<const std::uint8_t> radius,
                     std::span<const std::uint8_t> colour, int step_units);

// Throws core::Error (through `r` when given) when the atlas is larger than kMaxAtlasPixels.
void check_atlas(const AtlasLayout& a, ByteReader* r);

// The level maps of one model, made when first needed (both ends; cleared with a new model).
struct LevelCache {
  std::vector<LevelMap> maps;  // by level - 1
  std::vector<bool> made;
  const LevelMap& get(const SkelModel& m, int level) {
    if (made.size() != 100) {
      maps.resize(100);
      made.assign(100, false);
    }
    if (!made[std::size_t(level - 1)]) {
      maps[std::size_t(level - 1)] = make_level_map(m, level);
      made[std::size_t(level - 1)] = true;
    }
    return maps[std::size_t(level - 1)];
  }
  void clear() { made.clear(); }
};

}  // namespace ti::codec
