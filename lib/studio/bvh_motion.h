// BVH motion files played on the studio performer: retargeting onto another skeleton.
//
// The file format (io::parse_bvh(), io::BvhClip, forward kinematics, units) lives in
// io/bvh.h.
//
// BvhMotion retargets a clip onto a target skeleton (normally performer_skeleton()): every target
// link is mapped by name to a BVH joint (known naming schemes: docs/bvh.md), the link takes the
// joint's global rotation relative to the BVH rest pose, corrected for the difference between
// the two rest poses and turned so that the BVH rest pose's front faces +z. The root moves with
// the BVH root horizontally (in metres); vertically it is placed so that the body's lowest point
// is as high above the floor as the BVH skeleton's (scaled), which keeps the feet on the floor.
// Frames are interpolated (slerp) to any time.
//
// Errors throw core::Error naming the clip, e.g. when the target's links have no matching joints.
//
// Thread-safety: io::BvhClip and BvhOptions are value types; BvhMotion is immutable after
// construction.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/skeleton.h"
#include "io/bvh.h"
#include "motion.h"

namespace ti::studio {

struct BvhOptions {
  io::BvhUnit unit = io::BvhUnit::kAuto;
  // Skip frame 0 when it is a calibration T-pose (every non-root rotation channel near zero while
  // later frames are not).
  bool skip_t_pose = true;
  // Where the root goes horizontally (x, z), in the world: with centre_path, the middle of the
  // root's horizontal path over the clip (the centre of its bounding box), so that a walk stays
  // in the middle of the studio; without, where the clip starts.
  Eigen::Vector2d start_xz_m = Eigen::Vector2d::Zero();
  bool centre_path = true;
  // With centre_path: the largest horizontal extent (x or z) of the root's path. A longer walk
  // is shortened about its middle by the same factor in x and z, so that the performer stays
  // inside the studio's 2 x 2 m workspace (1.3 m leaves room for the arms and the stride; the
  // feet then slide a little). 0 = keep the path's length.
  double max_path_m = 1.3;
};

// A joint name as the naming schemes compare it: lower case, without a namespace
// ("mixamorig:Hips" -> "hips"), a "mixamorig" or "Bip01 " prefix, and separators (space, '_', '-',
// ':', '.'); "Bip01 L UpperArm" -> "lupperarm".
std::string normalize_joint_name(std::string_view name);

class BvhMotion final : public Motion {
 public:
  // Throws core::Error when a target link required for the body (pelvis, thighs, shins, upper
  // arms, forearms, and a head or neck) has no matching BVH joint; the message lists the names
  // tried.
  BvhMotion(io::BvhClip clip, core::Skeleton target, BvhOptions options = {});

  core::Pose pose_at(double t_s) const override;
  std::optional<double> duration_s() const override;

  const io::BvhClip& clip() const { return clip_; }
  io::BvhUnit unit() const { return unit_; }
  bool skipped_t_pose() const { return first_frame_ > 0; }
  // The factor the root's horizontal path was shortened by (BvhOptions::max_path_m); 1 = not.
  double path_scale() const { return path_scale_; }
  // For each target link, the BVH joint it follows (-1: follows its parent).
  const std::vector<int>& mapping() const { return mapping_; }
  // Name of the naming scheme that matched, e.g. "cmu-cgspeed", "cmu", "daz", "mixamo".
  const std::string& scheme() const { return scheme_; }

 private:
  io::BvhClip clip_;
  core::Skeleton target_;
  BvhOptions options_;
  io::BvhUnit unit_ = io::BvhUnit::kMetre;
  int first_frame_ = 0;
  std::string scheme_;
  std::vector<int> mapping_;
  std::vector<Eigen::Quaterniond> alignment_;  // per target link: target rest -> BVH rest
  Eigen::Quaterniond facing_ = Eigen::Quaterniond::Identity();  // BVH forward -> +z, about y
  std::vector<Eigen::Quaterniond> frame_globals_;               // frame-major, per target link
  std::vector<Eigen::Vector3d> frame_root_;                     // per frame, world root position
  double path_scale_ = 1;
};

}  // namespace ti::studio
