#include "skel_model_internal.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace ti::codec {
namespace {

// The model radius of a cell from its code in the radius image: base + (code - 128) x step, in
// kRadiusStep units, within 1..65535.
std::uint16_t model_radius(int base, int code, int step) {
  return std::uint16_t(std::clamp(base + (code - int(kResidualZero)) * step, 1, 65535));
}

}  // namespace

LevelMap make_level_map(const SkelModel& m, int level) {
  LevelMap map;
  map.level = level;
  std::vector<Eigen::Vector2i> sizes(m.shapes.size(), Eigen::Vector2i::Zero());
  map.cols.resize(m.shapes.size());
  map.rows.resize(m.shapes.size());
  map.block_start.assign(m.shapes.size(), 0);
  map.block_width.assign(m.shapes.size(), 0);
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    map.block_start[l] = map.blocks;
    if (g.empty())
      continue;
    const int w = scaled_side(g.width, level), h = scaled_side(g.height, level);
    sizes[l] = {w, h};
    map.block_width[l] = w;
    map.blocks += std::size_t(w) * std::size_t(h);
    map.cols[l].resize(std::size_t(g.width));
    for (int i = 0; i < g.width; ++i)
      map.cols[l][std::size_t(i)] = int((long long)i * w / g.width);
    map.rows[l].resize(std::size_t(g.height));
    for (int j = 0; j < g.height; ++j)
      map.rows[l][std::size_t(j)] = int((long long)j * h / g.height);
  }
  map.atlas = pack_atlas(sizes);
  map.model_any.assign(map.blocks, 0);
  if (!m.occupied.empty())
    for (std::size_t l = 0; l < m.shapes.size(); ++l)
      for (int j = 0; j < m.shapes[l].height; ++j)
        for (int i = 0; i < m.shapes[l].width; ++i)
          map.model_any[map.block(l, i, j)] |=
              m.occupied[pixel(m.atlas.boxes[l], m.atlas.width, i, j)];
  return map;
}

void finish_model(SkelModel& m) {
  m.cells = std::size_t(std::count(m.occupied.begin(), m.occupied.end(), std::uint8_t(1)));
  // The colour state in planes, which the reconstruction reads row by row.
  const std::size_t pixels = m.occupied.size();
  std::vector<std::uint8_t> planes(m.state_colour.size());
  for (std::size_t k = 0; k < pixels; ++k)
    for (std::size_t ch = 0; ch < 3; ++ch)
      planes[ch * pixels + k] = m.state_colour[3 * k + ch];
  m.state_colour = std::move(planes);
  m.on = m.occupied;
  m.blocks_level = 0;
  m.blocks.clear();
}

std::vector<std::uint8_t> grid_cells(const SkelModel& m) {
  std::vector<std::uint8_t> inside(m.atlas.pixels(), 0);
  for (std::size_t l = 0; l < m.shapes.size(); ++l)
    for (int j = 0; j < m.shapes[l].height; ++j)
      std::fill_n(inside.begin() + std::ptrdiff_t(pixel(m.atlas.boxes[l], m.atlas.width, 0, j)),
                  m.shapes[l].width, std::uint8_t(1));
  return inside;
}

void set_model_radius(SkelModel& m, std::span<const std::uint8_t> codes, int step) {
  for (std::size_t l = 0; l < m.shapes.size(); ++l)
    for (int j = 0; j < m.shapes[l].height; ++j)
      for (int i = 0; i < m.shapes[l].width; ++i) {
        const std::size_t k = pixel(m.atlas.boxes[l], m.atlas.width, i, j);
        m.state_radius[k] = model_radius(m.radius_base[l], codes[k], step);
      }
}

std::vector<std::uint8_t> previous_blocks(const SkelModel& m, const LevelMap& om) {
  return m.blocks_level == om.level ? m.blocks : om.model_any;
}

void apply_occupancy(SkelModel& m, const LevelMap& om, std::vector<std::uint8_t> now) {
  // Through plain pointers: stores to bytes could alias the vectors' own members.
  const std::uint8_t* __restrict any = om.model_any.data();
  const std::uint8_t* __restrict filled = m.occupied.data();
  const std::uint8_t* __restrict blocks = now.data();
  std::uint8_t* __restrict on = m.on.data();
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    const int* __restrict cols = om.cols[l].data();
    for (int j = 0; j < g.height; ++j) {
      const std::size_t block_row = om.block_start[l] + std::size_t(om.rows[l][std::size_t(j)]) *
                                                            std::size_t(om.block_width[l]);
      const std::size_t row = pixel(m.atlas.boxes[l], m.atlas.width, 0, j);
      for (int i = 0; i < g.width; ++i) {
        const std::size_t b = block_row + std::size_t(cols[i]), k = row + std::size_t(i);
        on[k] = blocks[b] & (filled[k] | (any[b] ^ 1));
      }
    }
  }
  m.blocks = std::move(now);
  m.blocks_level = om.level;
}

void apply_residuals(SkelModel& m, const LevelMap& lm, std::span<const std::uint8_t> radius,
                     std::span<const std::uint8_t> colour, int step_units) {
  const std::size_t pixels = m.state_radius.size();
  std::uint16_t* __restrict state_radius = m.state_radius.data();
  std::uint8_t* __restrict state_colour = m.state_colour.data();
  const std::uint8_t* __restrict dr = radius.data();
  const std::uint8_t* __restrict dc = colour.data();
  std::vector<std::int32_t> spread_r;
  std::vector<std::int16_t> spread_c;
  for (std::size_t l = 0; l < m.shapes.size(); ++l) {
    const GridShape& g = m.shapes[l];
    if (g.empty())
      continue;
    const std::size_t w = std::size_t(g.width);
    spread_r.resize(w);
    spread_c.resize(3 * w);
    std::int32_t* __restrict er = spread_r.data();
    std::int16_t* __restrict ec = spread_c.data();
    const int* __restrict cols = lm.cols[l].data();
    int spread_row = -1;
    for (int j = 0; j < g.height; ++j) {
      const int coarse = lm.rows[l][std::size_t(j)];
      if (coarse != spread_row) {
        const std::size_t coarse_row = pixel(lm.atlas.boxes[l], lm.atlas.width, 0, coarse);
        for (std::size_t i = 0; i < w; ++i) {
          const std::size_t b = coarse_row + std::size_t(cols[i]);
          er[i] = (int(dr[b]) - 128) * step_units;
          for (std::size_t ch = 0; ch < 3; ++ch)
            ec[ch * w + i] = std::int16_t(int(dc[3 * b + ch]) - 128);
        }
        spread_row = coarse;
      }
      const std::size_t row = pixel(m.atlas.boxes[l], m.atlas.width, 0, j);
      std::uint16_t* __restrict sr = state_radius + row;
      for (std::size_t i = 0; i < w; ++i)
        sr[i] = std::uint16_t(std::clamp(std::int32_t(sr[i]) + er[i], 0, 65535));
      for (std::size_t ch = 0; ch < 3; ++ch) {
        std::uint8_t* __restrict sc = state_colour + ch * pixels + row;
        const std::int16_t* __restrict e = ec + ch * w;
        for (std::size_t i = 0; i < w; ++i)
          sc[i] = std::uint8_t(std::clamp(std::int16_t(std::int16_t(sc[i]) + e[i]), std::int16_t(0),
                                          std::int16_t(255)));
      }
    }
  }
}

void check_atlas(const AtlasLayout& a, ByteReader* r) {
  if (a.pixels() > kMaxAtlasPixels) {
    const std::string message = "the link grids need an atlas of " + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + " pixels, more than allowed";
    if (r)
      r->fail(message);
    throw core::Error("tiskel: " + message);
  }
}

}  // namespace ti::codec
