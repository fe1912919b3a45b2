#include "surface_nets.h"

#include <cstdint>

namespace ti::studio {

// Long as one piece: the algorithm's two passes (vertices per cell, quads per edge).
TriangleMesh surface_nets(const Grid& g, const std::vector<float>& f) {
  TriangleMesh mesh;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  if (nx < 2 || ny < 2 || nz < 2 || f.size() != std::size_t(nx) * ny * nz)
    return mesh;
  auto at = [&](int i, int j, int k) { return f[(std::size_t(k) * ny + j) * nx + i]; };
  const int cx = nx - 1, cy = ny - 1, cz = nz - 1;
  std::vector<std::int32_t> cell_vertex(std::size_t(cx) * cy * cz, -1);
  auto cell_index = [&](int i, int j, int k) { return (std::size_t(k) * cy + j) * cx + i; };

  // Corner c of a cell: bit 0 -> +x, bit 1 -> +y, bit 2 -> +z.
  static constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                        {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int k = 0; k < cz; ++k)
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i) {
        float v[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          v[c] = at(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          inside += v[c] < 0;
        }
        if (inside == 0 || inside == 8)
          continue;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int n = 0;
        for (const auto& e : kEdges) {
          const float a = v[e[0]], b = v[e[1]];
          if ((a < 0) == (b < 0))
            continue;
          const float t = a / (a - b);
          Eigen::Vector3f pa((e[0] & 1), (e[0] >> 1) & 1, (e[0] >> 2) & 1);
          Eigen::Vector3f pb((e[1] & 1), (e[1] >> 1) & 1, (e[1] >> 2) & 1);
          sum += pa + t * (pb - pa);
          ++n;
        }
        const Eigen::Vector3f local = sum / float(n);
        const Eigen::Vector3f p =
            g.origin_m.cast<float>() +
            float(g.step_m) * (Eigen::Vector3f(float(i), float(j), float(k)) + local);
        cell_vertex[cell_index(i, j, k)] = static_cast<std::int32_t>(mesh.positions.size());
        mesh.positions.push_back(p);
      }

  // One quad per crossed grid edge, from the four cells around it. For the edge along axis d
  // starting at corner (i, j, k), the other two axes u, v form a right-handed (d, u, v) frame.
  auto emit = [&](int a, int b, int c, int d, bool flip) {
    if (a < 0 || b < 0 || c < 0 || d < 0)
      return;
    if (!flip) {
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    } else {
      mesh.triangles.push_back({a, c, b});
      mesh.triangles.push_back({a, d, c});
    }
  };
  auto vertex = [&](int i, int j, int k) -> int {
    if (i < 0 || j < 0 || k < 0 || i >= cx || j >= cy || k >= cz)
      return -1;
    return cell_vertex[cell_index(i, j, k)];
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const bool in0 = at(i, j, k) < 0;
        // x edge: cells (i, j-1..j, k-1..k); u = y, v = z.
        if (i + 1 < nx && in0 != (at(i + 1, j, k) < 0))
          emit(vertex(i, j - 1, k - 1), vertex(i, j, k - 1), vertex(i, j, k), vertex(i, j - 1, k),
               !in0);
        // y edge: u = z, v = x.
        if (j + 1 < ny && in0 != (at(i, j + 1, k) < 0))
          emit(vertex(i - 1, j, k - 1), vertex(i - 1, j, k), vertex(i, j, k), vertex(i, j, k - 1),
               !in0);
        // z edge: u = x, v = y.
        if (k + 1 < nz && in0 != (at(i, j, k + 1) < 0))
          emit(vertex(i - 1, j - 1, k), vertex(i, j - 1, k), vertex(i, j, k), vertex(i - 1, j, k),
               !in0);
      }
  return mesh;
}

}  // namespace ti::studio
