// Which link of a posed skeleton explains each point of a cloud, and the links' model points.
//
// Each link is a cylinder: its axis runs from its posed joint to its posed tip, its radius is the
// link's. A point belongs to the link whose cylinder surface is nearest (signed distance, so a
// thick torso and a thin arm beside it are told apart by their radii, not only by their axes;
// and flat end faces, not the round caps of capsules, so a thick chest does not swallow the thin
// neck above it), provided the point lies no farther than `max_outside` x radius + `margin_m`
// outside that surface; other points are explained by no link (-1): clutter, or a part of the
// body the skeleton does not model (a flared skirt).
//
// The model of a link (the tracker's initialisation) is its points carried back to the rest
// pose: p_rest = T_l^-1 p, with T_l the link's rest -> posed transform (core::forward_kinematics),
// so a model stays fixed while the link moves.
//
// Thread-safety: free functions without shared state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"

namespace ti::skeleton {

struct SegmentationOptions {
  double max_outside = 0.5;  // how far outside a capsule a point may lie, in link radii ...
  double margin_m = 0.03;    // ... plus this (depth noise, clothes)
};

struct Segmentation {
  std::vector<int> link;            // per point: link index, or -1
  std::vector<int> nearest;         // per point: the link whose surface is nearest (-1: not finite)
  std::vector<float> outside_m;     // per point: distance outside that link's cylinder (< 0 inside)
  std::vector<std::size_t> counts;  // per link: its points
  std::size_t unexplained = 0;      // points of no link
};

// `transforms`: per link, rest -> posed (core::forward_kinematics). Throws core::Error when their
// number is not the skeleton's.
Segmentation segment_points(const core::PointCloud& cloud, const core::Skeleton& skeleton,
                            const std::vector<Eigen::Isometry3d>& transforms,
                            const SegmentationOptions& options = {});

struct LinkModel {
  std::vector<Eigen::Vector3f> rest_points;  // the link's points in the rest pose, metres
  std::vector<core::Rgb8> colours;
};

// Per link, its points carried back to the rest pose (see the file comment).
std::vector<LinkModel> link_models(const core::PointCloud& cloud, const Segmentation& segmentation,
                                   const std::vector<Eigen::Isometry3d>& transforms);

// Distance from p to the segment a-b.
double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b);
// Signed distance from p to the surface of the cylinder of axis a-b and radius r (negative
// inside).
double cylinder_outside(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, double radius);

}  // namespace ti::skeleton
