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
#include <cstdint>
#include <span>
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
  std::vector<float> outside_m;     // per point: distance outside its link's capsule (< 0 inside)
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

// Posed cylinders of a skeleton (joint, tip, radius per link, world frame).
struct PosedCylinders {
  std::vector<Eigen::Vector3d> joint, tip;
  std::vector<double> radius;
  PosedCylinders(const core::Skeleton& skeleton, const std::vector<Eigen::Isometry3d>& transforms);
  int size() const { return int(joint.size()); }
};

// Which links can be nearest (by cylinder_outside) to the points of each cell of a coarse grid
// over a bounding box: cylinder_outside changes by at most the distance moved (it is
// 1-Lipschitz), so a link whose distance at a cell's centre, less the cell's half diagonal,
// exceeds another's plus the half diagonal is nearest to no point of the cell. Trying a point's
// candidates in the order given (link order) makes the same choice as trying every link (the
// bound has a margin for the rounding of the point's cell, found in float). Cells are
// filled when first asked for. Not thread-safe.
class LinkCandidates {
 public:
  // The grid covers `box`, in cells of `cell_m` (doubled until there are at most 128 along each
  // axis). The cylinders must outlive it.
  LinkCandidates(const PosedCylinders& cylinders, const core::BoundingBox& box,
                 double cell_m = 0.08);
  // The candidate links of the cell holding p, which must be finite. For a point outside the
  // box, the nearest cell's (which may then miss its nearest link).
  std::span<const std::int16_t> candidates(const Eigen::Vector3f& p) {
    const Eigen::Vector3f f = ((p - lo_f_) * inv_cell_).cwiseMax(0.0f).cwiseMin(top_);
    const std::size_t k = (std::size_t(f.z()) * std::size_t(dims_.y()) + std::size_t(f.y())) *
                              std::size_t(dims_.x()) +
                          std::size_t(f.x());
    if (first_[k] < 0)
      fill(k);
    return {list_.data() + first_[k], count_[k]};
  }

 private:
  void fill(std::size_t k);

  const PosedCylinders& cylinders_;
  Eigen::Vector3d lo_;
  double cell_ = 0;
  Eigen::Vector3i dims_;
  Eigen::Vector3f lo_f_, top_;  // the box's corner, the last cell's index (in float)
  float inv_cell_ = 0;
  double margin_ = 0;                // added to the half diagonal
  std::vector<std::int32_t> first_;  // per cell: into list_, or -1 before it is built
  std::vector<std::uint8_t> count_;
  std::vector<std::int16_t> list_;
  std::vector<double> centre_;  // scratch: per link, at the cell's centre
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
