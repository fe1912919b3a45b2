// The studio performer's skeleton: 17 links of an adult about 1.74 m tall, in its rest pose.
//
// Rest pose: standing at the origin on the floor (y = 0), facing +z, y up, so the performer's
// left is +x; arms in an "A" 45 degrees below horizontal, feet pointing forward (+z).
// Links (parents first): pelvis (root), spine, chest, neck, head, upper_arm_l, forearm_l, hand_l,
// upper_arm_r, forearm_r, hand_r, thigh_l, shin_l, foot_l, thigh_r, shin_r, foot_r.
// Suffix _l is the performer's left.
//
// Thread-safety: a pure function.
#pragma once

#include "core/skeleton.h"

namespace ti::studio {

core::Skeleton performer_skeleton();

}  // namespace ti::studio
