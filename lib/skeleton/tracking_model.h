// What the tracker knows of the performer's surface: per link, model points with outward normals
// in the link's rest frame, and a closest-point map over them (closest_point_map.h). Built once,
// from the first frame's cloud and the skeleton's pose in that frame (segmentation.h carries each
// link's points back to the rest pose); it moves rigidly with its link afterwards, so the model
// cannot drift.
//
// Normals come from the principal axes of each model point's neighbours within
// `normal_radius_m` (the eigenvector of the smallest eigenvalue), turned to point away from the
// link's axis.
//
// Thread-safety: build_tracking_model and refine_link_surface are pure functions (the latter
// changes only its argument).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <span>
#include <vector>

#include "closest_point_map.h"
#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "segmentation.h"

namespace ti::skeleton {

struct ModelOptions {
  SegmentationOptions segmentation;
  double voxel_m = 0.01;          // spacing of the model points
  double normal_radius_m = 0.03;  // neighbourhood of the normal estimate
  double cell_m = 0.01;           // closest-point map cell
  double reach_m = 0.05;          // farthest correspondence the fine map answers
  // A second, coarse map answers farther (fast limbs): one model point per coarse_voxel_m.
  double coarse_voxel_m = 0.02;
  double coarse_cell_m = 0.025;
  double coarse_reach_m = 0.2;
  std::size_t min_points = 8;  // a link with fewer model points has no model (never fitted)
};

struct LinkSurface {
  std::vector<Eigen::Vector3f> points;   // rest frame, metres
  std::vector<Eigen::Vector3f> normals;  // rest frame, unit, outwards
  ClosestPointMap map;                   // within ModelOptions::reach_m
  ClosestPointMap coarse;                // within coarse_reach_m, from a subset of the points
  std::vector<std::uint32_t> sample;     // that subset: one point per coarse voxel
};

struct TrackingModel {
  std::vector<LinkSurface> links;  // one per skeleton link (empty: too few points)
  std::size_t points = 0;          // model points, all links
  std::size_t segmented = 0;       // cloud points given to a link
  std::size_t unexplained = 0;     // cloud points of no link
};

// `transforms`: the skeleton's rest -> posed transforms in the cloud's frame. Throws core::Error
// when no link gets a model.
TrackingModel build_tracking_model(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                                   const std::vector<Eigen::Isometry3d>& transforms,
                                   const ModelOptions& options = {});

// Moves each model point of `surface` along its normal to the weighted mean, along that normal,
// of the `points` within `radius_m` of its normal line and 2 x `radius_m` of it (observations in
// the link's rest frame, each weighted by how many it stands for), so that the scatter of noisy
// depth about the surface averages out (a thick shell of points collapses onto its middle); a model
// point with less than `min_weight` near it stays. The points keep their order, normals and number;
// the closest-point maps are rebuilt. Returns whether any point moved. Throws core::Error when the
// weights do not match the points or the radius is not positive.
bool refine_link_surface(LinkSurface& surface, std::span<const Eigen::Vector3f> points,
                         std::span<const float> weights, const ModelOptions& options,
                         double radius_m, double min_weight);

}  // namespace ti::skeleton
