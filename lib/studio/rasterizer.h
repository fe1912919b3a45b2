// A small CPU rasterizer for the studio: projection through a calibrated camera (with its lens
// distortion), back-face culling, z-buffered triangle filling with interpolated per-vertex
// attributes.
//
// Projection applies the distortion to each vertex exactly (vertices beyond the radius where the
// radial distortion folds back are not drawn) and fills straight edges between them; the body's
// triangles are about a centimetre across, so the error of not bending edges is far below a pixel.
// Depth is interpolated as 1/z (perspective-correct), attributes linearly. Pixel (0, 0) is the
// centre of the top-left pixel; a pixel is covered when its centre lies inside or on a triangle's
// edge.
//
// Thread-safety: Projector is immutable; rasterize() writes only to its arguments.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "core/camera.h"

namespace ti::studio {

struct Projected {
  std::vector<float> u, v;   // distorted pixel coordinates
  std::vector<float> inv_z;  // 1 / camera z (1/m); 0 = not projectable (behind, or far outside)
};

class Projector {
 public:
  explicit Projector(const core::Camera& camera);
  void project(std::span<const Eigen::Vector3f> world_m, Projected& out) const;
  const core::Camera& camera() const { return camera_; }

 private:
  core::Camera camera_;
  Eigen::Matrix3f world_to_camera_;
  Eigen::Vector3f centre_;
  float fx_, fy_, cx_, cy_, k1_, k2_, k3_, p1_, p2_;
  float max_r2_;  // squared normalised radius up to which the distortion is monotonic
};

// Target of rasterize(): width x height, inv_z = 0 where nothing was drawn.
template <int C>
struct RasterTarget {
  int width = 0, height = 0;
  std::vector<float> inv_z;
  std::vector<std::array<float, C>> attributes;
  void reset(int w, int h) {
    width = w;
    height = h;
    inv_z.assign(std::size_t(w) * h, 0.0f);
    attributes.resize(std::size_t(w) * h);
  }
};

// Draws every front-facing triangle (counter-clockwise seen from outside) whose three vertices
// project. `attributes` holds C floats per vertex.
template <int C>
void rasterize(const Projected& projected, std::span<const std::array<int, 3>> triangles,
               std::span<const std::array<float, C>> attributes, RasterTarget<C>& target);

extern template void rasterize<1>(const Projected&, std::span<const std::array<int, 3>>,
                                  std::span<const std::array<float, 1>>, RasterTarget<1>&);
extern template void rasterize<3>(const Projected&, std::span<const std::array<int, 3>>,
                                  std::span<const std::array<float, 3>>, RasterTarget<3>&);

}  // namespace ti::studio
