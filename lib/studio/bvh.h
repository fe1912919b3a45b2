// BVH motion files: parsing, forward kinematics, and playback retargeted onto another skeleton.
//
// parse_bvh() reads any standard BVH file: a HIERARCHY of ROOT/JOINT nodes with OFFSET and
// CHANNELS (any number and order of X/Y/Zposition and X/Y/Zrotation channels per joint, typically
// 6 on the root and 3 elsewhere), End Site blocks, then MOTION with "Frames:" and "Frame Time:"
// and one line of channel values per frame. LF, CRLF or CR line endings, tabs or spaces. Rotations
// are in degrees and are applied in the order the CHANNELS line lists them (intrinsic: the local
// rotation is R = R_c1 * R_c2 * R_c3 for channels c1 c2 c3), after the joint's translation
// (OFFSET plus any position channels). Angles may wrap past 360 degrees.
//
// Errors throw core::Error naming the file (`name`) and the line, e.g.
// "walk.bvh:212: frame 3 has 93 values, the hierarchy declares 96 channels".
//
// BvhMotion retargets a clip onto a target skeleton (normally performer_skeleton()): every target
// link is mapped by name to a BVH joint (known naming schemes: docs/bvh.md), the link takes the
// joint's global rotation relative to the BVH rest pose, corrected for the difference between
// the two rest poses and turned so that the BVH rest pose's front faces +z. The root moves with
// the BVH root horizontally (in metres); vertically it is placed so that the body's lowest point
// is as high above the floor as the BVH skeleton's (scaled), which keeps the feet on the floor.
// Frames are interpolated (slerp) to any time.
//
// Thread-safety: BvhClip is a value type; BvhMotion is immutable after construction.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/skeleton.h"
#include "motion.h"

namespace ti::studio {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhClip::joints; parents precede children; -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // file units
  std::vector<BvhChannel> channels;
  int first_channel = 0;                    // index of its first value in a frame's values
  std::optional<Eigen::Vector3d> end_site;  // End Site offset, file units
};

struct BvhClip {
  std::string name;  // the name given to parse_bvh(), for messages
  std::vector<BvhJoint> joints;
  int channel_count = 0;
  int frame_count = 0;
  double frame_time_s = 0;
  std::vector<double> values;  // frame_count x channel_count, frame-major

  int find(std::string_view joint_name) const;  // -1 when absent
  // Global transform of every joint in file units at frame `frame` (0-based), the root's parent
  // being the identity: G_j = G_parent * Translation(offset + position channels) * rotations.
  std::vector<Eigen::Isometry3d> global_transforms(int frame) const;
  // The same for the rest pose (all channels zero).
  std::vector<Eigen::Isometry3d> rest_transforms() const;
};

BvhClip parse_bvh(std::string_view text, std::string_view name);
// Reads and parses a file; throws core::Error when it cannot be read.
BvhClip load_bvh(const std::filesystem::path& path);

// Length units a BVH file may use.
enum class BvhUnit { kAuto, kMetre, kCentimetre, kMillimetre, kInch, kFoot, kCmu };
// Metres per file unit of a unit (kCmu: 0.0254 / 0.45 m, the CMU ASF unit).
double metres_per_unit(BvhUnit unit);
// Guesses the unit from the rest-pose height of the skeleton (assumed to be an adult of 1.2 to
// 2.2 m). Throws core::Error when no unit gives a plausible height.
BvhUnit detect_unit(const BvhClip& clip);
std::string_view unit_name(BvhUnit unit);  // "m", "cm", "mm", "inch", "foot", "cmu", "auto"

struct BvhOptions {
  BvhUnit unit = BvhUnit::kAuto;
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
  BvhMotion(BvhClip clip, core::Skeleton target, BvhOptions options = {});

  core::Pose pose_at(double t_s) const override;
  std::optional<double> duration_s() const override;

  const BvhClip& clip() const { return clip_; }
  BvhUnit unit() const { return unit_; }
  bool skipped_t_pose() const { return first_frame_ > 0; }
  // The factor the root's horizontal path was shortened by (BvhOptions::max_path_m); 1 = not.
  double path_scale() const { return path_scale_; }
  // For each target link, the BVH joint it follows (-1: follows its parent).
  const std::vector<int>& mapping() const { return mapping_; }
  // Name of the naming scheme that matched, e.g. "cmu-cgspeed", "cmu", "daz", "mixamo".
  const std::string& scheme() const { return scheme_; }

 private:
  BvhClip clip_;
  core::Skeleton target_;
  BvhOptions options_;
  BvhUnit unit_ = BvhUnit::kMetre;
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
