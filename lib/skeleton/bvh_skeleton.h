// A tracking skeleton (core/skeleton.h) from the hierarchy of a BVH file (io/bvh.h), in its
// rest pose (every channel zero, BvhClip::rest_transforms()), in metres: a performer recorded
// with motion capture can be tracked with the skeleton of the capture (docs/skeleton-file.md,
// "From a BVH hierarchy").
//
// Rules
// - Links: every BVH joint that has children or an End Site becomes a link named like the joint,
//   from the joint's rest position to its tip. The tip is the rest position of its main child,
//   the child with the most descendants (ties: the first child in the file); a joint without
//   children ends at its End Site. A joint with neither (a leaf without an End Site) is no link.
// - Zero length: a joint less than kBvhMinLinkLengthM (1 mm) from its tip is no link either
//   (CMU files have such joints: Hips, whose main child lowerback starts where Hips is; the
//   wrists, whose main child lhand/rhand does too). Links hang from their nearest ancestor joint
//   that is a link.
// - Root: when the root joint is a link, it is the root link. Otherwise the root link is the
//   first link met going down the main children from the root joint (for the CMU files:
//   lowerback, from the hips to the chest), or, when that path has none, the first link in the
//   file. Links without an ancestor that is a link (the CMU hip joints) hang from the root link.
//   The root link comes first, then the other links in the order of the file, which is parents
//   first, so the result is one tree with the root (parent -1) at index 0.
// - Positions: the rest positions of the file (no translation or rotation), times the unit's
//   metres per file unit (BvhSkeletonOptions::unit; kAuto: io::detect_unit()).
// - Radius: default_radius_ratio x the link's length, clamped to [min_radius_m, max_radius_m]. A
//   BVH file has no flesh: radii measured from a cloud of the performer fit better.
//
// Errors throw core::Error naming the clip (BvhClip::name), e.g. "skeleton from BVH clip
// 'dot.bvh': no link of non-zero length (...)".
//
// Thread-safety: a free function without shared state.
#pragma once

#include "core/skeleton.h"
#include "io/bvh.h"

namespace ti::skeleton {

// A joint closer than this to its tip is no link.
inline constexpr double kBvhMinLinkLengthM = 0.001;

struct BvhSkeletonOptions {
  io::BvhUnit unit = io::BvhUnit::kAuto;  // of the file; kAuto: io::detect_unit()
  double default_radius_ratio = 0.25;     // radius / length, > 0
  double min_radius_m = 0.03;             // > 0
  double max_radius_m = 0.15;             // >= min_radius_m
};

// Throws core::Error when the clip is inconsistent (io::check_clip()), its unit cannot be
// detected, the options are out of range, or no joint gives a link of non-zero length.
core::Skeleton skeleton_from_bvh(const io::BvhClip& clip, const BvhSkeletonOptions& options = {});

}  // namespace ti::skeleton
