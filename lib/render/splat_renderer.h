// Point splatting with a z-buffer: every point of a cloud is drawn as a square of pixels (its
// splat), the nearest point wins each pixel. The splat's edge is the point spacing seen from the
// camera (focal length x spacing / depth) times `splat_scale`, at least one pixel, so that a
// surface sampled at that spacing renders closed at any distance and a far point stays small.
//
// The point spacing is given, or estimated from the cloud (estimate_point_spacing(): from how
// many cells of a coarse grid the points fill, O(n)).
//
// An optional skeleton overlay draws line segments (bones) and dots (joints) over the image.
//
// Thread-safety: render() is reentrant; an Image is a plain value.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Geometry>
#include <string>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "view_camera.h"

namespace ti::render {

struct RenderSettings {
  int width = 640, height = 480;
  core::Rgb8 background{0, 0, 0};
  double point_spacing_m = 0;  // 0: estimate_point_spacing() of each cloud
  double splat_scale = 1.5;    // splat edge / projected spacing
  int max_splat_px = 16;       // larger splats are clipped to this edge
  friend bool operator==(const RenderSettings&, const RenderSettings&) = default;
};

// Throws core::Error naming the setting for a size that is not positive or beyond 16384, a
// spacing that is negative or not finite, a scale that is not positive, or a splat limit below 1.
void validate(const RenderSettings& settings);

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 bytes per pixel, row-major, R G B
  std::vector<float> depth_m;     // camera depth per pixel, +infinity where nothing was drawn
  bool covered(std::size_t pixel) const {
    return depth_m[pixel] != std::numeric_limits<float>::infinity();
  }
  std::size_t covered_pixels() const;
};

// The typical distance between neighbouring points of a surface sampled by `cloud`: with n
// points filling k cells of a grid of edge c (much coarser than the spacing), a surface sampled
// at spacing s has n = A / s^2 and k = 1.5 A / c^2 (a plane cuts 1.5 times its area in cells on
// average over its directions), so s = c sqrt(k / (1.5 n)). 0 for fewer than 8 finite points.
double estimate_point_spacing(const core::PointCloud& cloud);

struct RenderStats {
  std::size_t drawn = 0;       // points in front of the camera and inside the image
  double spacing_m = 0;        // the point spacing used
  int splat_px_at_target = 0;  // splat edge at the target's distance
};

// Renders `cloud` seen by `camera` into `out` (resized to the settings' size). Non-finite points
// are skipped. Throws core::Error for invalid settings or camera (validate(), Projector).
RenderStats render_cloud(const core::PointCloud& cloud, const ViewCamera& camera,
                         const RenderSettings& settings, Image& out);

// A bone of a skeleton overlay: two world points.
struct Segment {
  Eigen::Vector3d a, b;
};

// The bones of a posed skeleton: every link from its joint to its tip, moved by its rest -> posed
// transform. Throws core::Error when there is not one transform per link.
std::vector<Segment> skeleton_bones(const core::Skeleton& skeleton,
                                    std::span<const Eigen::Isometry3d> transforms);

// Draws `bones` (lines `line_px` wide) and their end points (dots twice as wide) over `image`,
// in front of everything (no depth test), in `colour`; the pixels drawn count as covered (depth
// 0). Bones are clipped at the near plane and to the image.
void draw_skeleton(std::span<const Segment> bones, const ViewCamera& camera, core::Rgb8 colour,
                   int line_px, Image& image);

// Bones drawn over a rendering in one colour.
struct Overlay {
  std::span<const Segment> bones;
  core::Rgb8 colour;
};

// Six views 60 degrees apart (six_views(base)) in a grid of 3 columns and 2 rows filling the
// settings' size (each tile a third of the width and half the height, the last column and row
// taking what division leaves over); the overlays drawn in each tile, in order. Throws
// core::Error for a size smaller than 3 x 2 or invalid settings.
RenderStats render_tiled(const core::PointCloud& cloud, const ViewCamera& base,
                         const RenderSettings& settings, Image& out,
                         std::span<const Overlay> overlays = {}, int line_px = 1);

// A point as text: three comma-separated numbers in metres ("0,0.9,0"; spaces allowed). Throws
// core::Error naming what is wrong.
Eigen::Vector3d parse_point(const std::string& text);

}  // namespace ti::render
