// An articulated skeleton (a tree of rigid links joined at joints) and its pose.
//
// Conventions
// - World frame, metres, y up. The rest pose is the pose in which every local rotation is the
//   identity; rest positions are given in world coordinates.
// - A link starts at its joint (the point it rotates about, shared with its parent) and ends at its
//   tip (the child's joint, or an end point for terminal links such as the head, hands and feet).
// - Links are stored parents first: links[i].parent < i, and the root (index 0) has parent -1.
// - A pose holds, per link, its rotation relative to its parent (for the root: relative to the
//   world), and the root joint's position. The global rotation of link l is
//   R_l = R_parent(l) * local_rotations[l], and its joint sits at
//   joint_l = joint_parent + R_parent * (joint_rest_l - joint_rest_parent).
// - forward_kinematics() returns, per link, the rigid transform T_l that carries a point attached
// to
//   the link from its rest position to its posed position: T_l(p) = R_l (p - joint_rest_l) +
//   joint_l.
//
// Thread-safety: value types and free functions without shared state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace ti::core {

struct Link {
  std::string name;
  int parent = -1;
  Eigen::Vector3d joint_rest_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_rest_m = Eigen::Vector3d::Zero();
  double radius_m = 0;  // typical radius of the body around the link

  double length_m() const { return (tip_rest_m - joint_rest_m).norm(); }
  // Unit vector from joint to tip at rest.
  Eigen::Vector3d axis_rest() const { return (tip_rest_m - joint_rest_m).normalized(); }
  friend bool operator==(const Link&, const Link&) = default;
};

// A link from its parts (rest positions in world coordinates).
Link make_link(std::string name, int parent, const Eigen::Vector3d& joint_rest_m,
               const Eigen::Vector3d& tip_rest_m, double radius_m);

// Why `name` cannot be a link's name, or "" when it can. A name is 1 to 64 bytes of letters,
// digits, '_', '-' and ' ' (ASCII), starting with a letter or '_': it is a key of the pose file
// (docs/skeleton-file.md) and is sent in key frames (docs/bitstream.md).
inline constexpr std::size_t kMaxLinkNameBytes = 64;
std::string link_name_problem(std::string_view name);
// Whether a link name may have `c` (a letter, a digit, '_', '-' or ' '); the first character
// must also not be a digit, '-' or ' '.
constexpr bool is_link_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == ' ';
}

struct Skeleton {
  std::vector<Link> links;

  int size() const { return static_cast<int>(links.size()); }
  // Index of the link called `name`, or -1.
  int find(std::string_view name) const;
  // Index of the link called `name`; throws Error "<who>: the skeleton has no link '<name>'".
  int require(std::string_view name, std::string_view who) const;
  // Throws Error when the links are not a tree stored parents first, a name repeats or is not a
  // link name (link_name_problem()), a length is zero or a value is not finite.
  void validate() const;
  friend bool operator==(const Skeleton&, const Skeleton&) = default;
};

struct Pose {
  Eigen::Vector3d root_position_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Quaterniond> local_rotations;  // one per link, unit quaternions

  // The rest pose of `skeleton`: identity rotations, root at its rest position.
  static Pose rest(const Skeleton& skeleton);
};

// Per link, the rest -> posed rigid transform T_l (see the file comment). Throws Error when the
// pose does not have one rotation per link.
std::vector<Eigen::Isometry3d> forward_kinematics(const Skeleton& skeleton, const Pose& pose);

// Posed joint positions (the translation of T_l applied to joint_rest_l), one per link.
std::vector<Eigen::Vector3d> joint_positions(const Skeleton& skeleton,
                                             const std::vector<Eigen::Isometry3d>& transforms);

// Global rotations R_l of a pose, one per link.
std::vector<Eigen::Quaterniond> global_rotations(const Skeleton& skeleton, const Pose& pose);

// Local rotations from global ones: local_l = R_parent^-1 R_l (root: R_root).
std::vector<Eigen::Quaterniond> local_from_global(const Skeleton& skeleton,
                                                  const std::vector<Eigen::Quaterniond>& global);

}  // namespace ti::core
