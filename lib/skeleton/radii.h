// Link radii measured from a cloud of the performer in a known pose.
//
// The tracker assigns the first frame's points to links by their distance to each link's
// cylinder (segmentation.h), so it needs radii near the body's: from uniform radii of 5 cm the
// studio's walking clip (CMU 131_02, body samples) is lost (a mean joint error of 277 mm against
// 8 mm). A BVH hierarchy has no flesh and a hand-written skeleton file may have rough radii; this
// measures them instead.
//
// Method
// 1. Every finite point goes to the link whose axis (the segment from its posed joint to its
//    posed tip) is nearest, if that is within `max_radius_m`; radii play no part, so a wrong
//    guess cannot hide a thick link's surface.
// 2. A link's radius is the `quantile` of the axis distances of its points that lie beside the
//    axis (their projection falls between joint and tip; the points beyond an end, a joint's
//    rounded surface, say nothing of the radius), clamped to [min_radius_m, max_radius_m].
// 3. Then, up to `refinements` times, the points are segmented as the tracker does
//    (segment_points() with `segmentation`, the tracker's ModelOptions::segmentation: nearest
//    cylinder surface, within its allowance) with the radii so far, and step 2 runs again; it
//    stops once no radius moved by more than 1 %.
// A link with fewer than `min_points` points beside its axis keeps the skeleton's radius. The cloud
// should show every link: a link with no points of its own, lying beside a thicker one, takes
// that one's surface for its own.
//
// Thread-safety: a free function without shared state.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "segmentation.h"

namespace ti::skeleton {

struct RadiusOptions {
  double quantile = 0.5;        // of the axis distances, in [0, 1]
  double min_radius_m = 0.01;   // > 0
  double max_radius_m = 0.4;    // >= min_radius_m; also the farthest a point may be from an axis
  std::size_t min_points = 20;  // beside the axis, for a link to be measured
  int refinements = 3;          // >= 0
};

struct RadiusMeasurement {
  core::Skeleton skeleton;          // the input's, with the measured radii
  std::vector<std::size_t> points;  // per link: the points its radius was measured from
  std::vector<bool> measured;       // per link: false when it kept the input's radius
  int refinements = 0;              // segmentations run after the first assignment
};

// Throws core::Error naming the option out of range.
void check_radius_options(const RadiusOptions& options);

// `transforms`: per link, rest -> posed (core::forward_kinematics of the cloud's pose). Throws
// core::Error when their number is not the skeleton's or the options are out of range.
RadiusMeasurement measure_radii(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                                const std::vector<Eigen::Isometry3d>& transforms,
                                const RadiusOptions& options = {},
                                const SegmentationOptions& segmentation = {});

}  // namespace ti::skeleton
