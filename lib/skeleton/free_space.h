// Where the cameras saw through: the free-space evidence of one frame, for the tracker's
// objective (after Ganapathi et al., "Real-time human pose tracking from range data", ECCV 2012).
//
// A camera that sees a surface at depth d along a ray has seen through everything in front of it:
// a model point placed there is where the performer is not. Each view (a cluster's reference
// camera, as calibrated) keeps a coarse image of the frame's points as it would see them: per
// coarse pixel, the depth of the nearest point (of any cluster) projecting into it or into the
// pixels around it. A point p is **free** when some view, looking at p, has
// - no point at all in p's coarse pixel and those around it (p is outside what the rig saw of the
//   performer in that view: its silhouette, as the cloud draws it), or
// - its nearest point there more than `margin_m` behind p (p lies in front of every surface
//   observed along that ray).
// Points outside a view's image, or behind its camera, say nothing there. The fused cloud of all
// clusters draws each view's silhouette, so a hole in one cluster's depth does not open free
// space where another cluster saw the performer.
//
// Queries are answered for the centre of a cell of a grid over the frame's points (`cell_m`) and
// cached until the next build(): the tracker asks about the same places many times a frame.
//
// Thread-safety: one instance per thread (free() fills the cache).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/camera.h"

namespace ti::skeleton {

struct FreeSpaceOptions {
  int pixel_step = 4;      // a coarse pixel is pixel_step x pixel_step camera pixels
  int dilation = 1;        // coarse pixels around a point's own that it counts in
  double margin_m = 0.05;  // how far in front of the nearest observed surface p must lie
  double cell_m = 0.02;    // the cache's cells
};

// Throws core::Error for options out of range (steps and cells not positive, a negative dilation
// or margin).
void check_free_space_options(const FreeSpaceOptions& options);

class FreeSpace {
 public:
  FreeSpace() = default;
  // Throws core::Error for a camera without an image size or for invalid options.
  explicit FreeSpace(std::vector<core::Camera> views, FreeSpaceOptions options = {});

  bool has_views() const { return !views_.empty(); }
  std::size_t views() const { return views_.size(); }

  // The frame's points (the tracker's cluster Q): redraws every view and empties the cache.
  void build(std::span<const Eigen::Vector3f> points);

  // Whether some view saw through p (see the file comment); false before build(), without views
  // and for NaN.
  bool free(const Eigen::Vector3f& p);
  // The same without the cache, at p itself.
  bool free_exact(const Eigen::Vector3f& p) const;

 private:
  struct View {
    Eigen::Matrix3f r_inv;  // world -> camera
    Eigen::Vector3f t_inv;
    float fx, fy, cx, cy;
    bool distorted;
    core::Camera camera;
    int cols, rows;             // coarse pixels
    std::vector<float> near_m;  // per coarse pixel: nearest depth around it, +inf: none
  };
  // The coarse pixel of camera point c in view v, or -1 outside the image.
  static int pixel_of(const View& v, const Eigen::Vector3f& c, int step);

  FreeSpaceOptions options_;
  std::vector<View> views_;
  bool built_ = false;
  // The cache: 0 unknown, 1 free, 2 not free, per cell of a grid over the points' box.
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 0;
  unsigned nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint8_t> cache_;
};

}  // namespace ti::skeleton
