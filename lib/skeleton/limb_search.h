// The articulated tracker's limb search (tracker.h, TrackerOptions::limb_search; internal to
// lib/skeleton): which links make the limbs and the torso, and the directions a limb is tried in.
// ArticulatedTracker::search_limbs, in limb_search.cpp, searches for a limb that lost its points:
// its first link swung in every direction (the next link as it was, or straightened), then the
// next link too from the best of those, each place scored by the objective over the points within
// the limb's reach (tracking_costs.h); the best few refined on their own and then with the whole
// skeleton, one kept when the whole objective falls.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/skeleton.h"

namespace ti::skeleton {

// The links of the limbs, each limb's chain top first: a limb is a link below a branching link
// whose subtree is a chain. `subtree`: per link, itself and its descendants; `children`: per link,
// how many it has.
std::vector<int> find_limbs(const core::Skeleton& skeleton,
                            const std::vector<std::vector<int>>& subtree,
                            const std::vector<int>& children);

// The torso: the links below the root that are in no limb of `limbs` (spine, chest).
std::vector<int> torso_links(const core::Skeleton& skeleton, const std::vector<int>& limbs);

// `n` directions a limb is tried in, unit: a Fibonacci lattice on the sphere.
std::vector<Eigen::Vector3d> limb_directions(int n);

}  // namespace ti::skeleton
