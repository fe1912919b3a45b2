#include "rasterizer.h"

#include <algorithm>
#include <cmath>

namespace ti::studio {

Projector::Projector(const core::Camera& camera) : camera_(camera) {
  world_to_camera_ = camera.extrinsics.rotation.transpose().cast<float>();
  centre_ = camera.extrinsics.translation_m.cast<float>();
  fx_ = float(camera.intrinsics.fx);
  fy_ = float(camera.intrinsics.fy);
  cx_ = float(camera.intrinsics.cx);
  cy_ = float(camera.intrinsics.cy);
  k1_ = float(camera.distortion.k1);
  k2_ = float(camera.distortion.k2);
  k3_ = float(camera.distortion.k3);
  p1_ = float(camera.distortion.p1);
  p2_ = float(camera.distortion.p2);
  // The radial model r_d = r (1 + k1 r^2 + k2 r^4 + k3 r^6) folds back where its derivative
  // 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 first reaches zero: points beyond that radius would land
  // inside the image as ghosts. Project only up to 98 % of it (and at most r = 3, 72 degrees off
  // axis, beyond any of the rig's fields of view).
  const auto& d = camera.distortion;
  double limit = 3.0;
  for (double r = 0.001; r < 3.0; r += 0.001) {
    const double r2 = r * r;
    if (1 + r2 * (3 * d.k1 + r2 * (5 * d.k2 + r2 * 7 * d.k3)) <= 0) {
      limit = 0.98 * r;
      break;
    }
  }
  max_r2_ = float(limit * limit);
}

void Projector::project(std::span<const Eigen::Vector3f> world, Projected& out) const {
  const std::size_t n = world.size();
  out.u.resize(n);
  out.v.resize(n);
  out.inv_z.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f c = world_to_camera_ * (world[i] - centre_);
    if (c.z() < 0.05f) {
      out.inv_z[i] = 0;
      out.u[i] = out.v[i] = 0;
      continue;
    }
    const float iz = 1.0f / c.z();
    const float x = c.x() * iz, y = c.y() * iz;
    const float r2 = x * x + y * y;
    if (r2 > max_r2_) {
      out.inv_z[i] = 0;
      out.u[i] = out.v[i] = 0;
      continue;
    }
    const float radial = 1 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
    const float xd = x * radial + 2 * p1_ * x * y + p2_ * (r2 + 2 * x * x);
    const float yd = y * radial + p1_ * (r2 + 2 * y * y) + 2 * p2_ * x * y;
    out.u[i] = fx_ * xd + cx_;
    out.v[i] = fy_ * yd + cy_;
    out.inv_z[i] = iz;
  }
}

template <int C>
void rasterize(const Projected& pr, std::span<const std::array<int, 3>> triangles,
               std::span<const std::array<float, C>> attr, RasterTarget<C>& t) {
  const int w = t.width, h = t.height;
  for (const auto& tri : triangles) {
    int a = tri[0], b = tri[1], c = tri[2];
    if (pr.inv_z[a] == 0 || pr.inv_z[b] == 0 || pr.inv_z[c] == 0)
      continue;
    float ax = pr.u[a], ay = pr.v[a], bx = pr.u[b], by = pr.v[b], cx = pr.u[c], cy = pr.v[c];
    float area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    // Outward counter-clockwise triangles facing the camera have negative area in image
    // coordinates (y down).
    if (area >= 0)
      continue;
    std::swap(b, c);
    std::swap(bx, cx);
    std::swap(by, cy);
    area = -area;
    const int x0 = std::max(0, int(std::ceil(std::min({ax, bx, cx}))));
    const int x1 = std::min(w - 1, int(std::floor(std::max({ax, bx, cx}))));
    const int y0 = std::max(0, int(std::ceil(std::min({ay, by, cy}))));
    const int y1 = std::min(h - 1, int(std::floor(std::max({ay, by, cy}))));
    if (x0 > x1 || y0 > y1)
      continue;
    const float inv_area = 1.0f / area;
    const float za = pr.inv_z[a], zb = pr.inv_z[b], zc = pr.inv_z[c];
    const auto& fa = attr[a];
    const auto& fb = attr[b];
    const auto& fc = attr[c];
    // Edge functions at (x0, y0) and their steps: e_bc weights a, e_ca weights b, e_ab weights c.
    const float dbc_x = -(cy - by), dbc_y = (cx - bx);
    const float dca_x = -(ay - cy), dca_y = (ax - cx);
    const float dab_x = -(by - ay), dab_y = (bx - ax);
    float row_bc = (cx - bx) * (y0 - by) - (cy - by) * (x0 - bx);
    float row_ca = (ax - cx) * (y0 - cy) - (ay - cy) * (x0 - cx);
    float row_ab = (bx - ax) * (y0 - ay) - (by - ay) * (x0 - ax);
    for (int y = y0; y <= y1; ++y) {
      float e_bc = row_bc, e_ca = row_ca, e_ab = row_ab;
      std::size_t idx = std::size_t(y) * w + x0;
      for (int x = x0; x <= x1; ++x, ++idx) {
        if (e_bc >= 0 && e_ca >= 0 && e_ab >= 0) {
          const float wa = e_bc * inv_area, wb = e_ca * inv_area, wc = e_ab * inv_area;
          const float iz = wa * za + wb * zb + wc * zc;
          if (iz > t.inv_z[idx]) {
            t.inv_z[idx] = iz;
            auto& out = t.attributes[idx];
            for (int k = 0; k < C; ++k)
              out[k] = wa * fa[k] + wb * fb[k] + wc * fc[k];
          }
        }
        e_bc += dbc_x;
        e_ca += dca_x;
        e_ab += dab_x;
      }
      row_bc += dbc_y;
      row_ca += dca_y;
      row_ab += dab_y;
    }
  }
}

template void rasterize<1>(const Projected&, std::span<const std::array<int, 3>>,
                           std::span<const std::array<float, 1>>, RasterTarget<1>&);
template void rasterize<3>(const Projected&, std::span<const std::array<int, 3>>,
                           std::span<const std::array<float, 3>>, RasterTarget<3>&);

}  // namespace ti::studio
