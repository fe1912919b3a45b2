#include "skeleton.h"

#include <cmath>
#include <set>

#include "error.h"

namespace ti::core {

Link make_link(std::string name, int parent, const Eigen::Vector3d& joint_rest_m,
               const Eigen::Vector3d& tip_rest_m, double radius_m) {
  Link l;
  l.name = std::move(name);
  l.parent = parent;
  l.joint_rest_m = joint_rest_m;
  l.tip_rest_m = tip_rest_m;
  l.radius_m = radius_m;
  return l;
}

std::string link_name_problem(std::string_view name) {
  if (name.empty())
    return "empty";
  if (name.size() > kMaxLinkNameBytes)
    return std::to_string(name.size()) + " bytes, more than " + std::to_string(kMaxLinkNameBytes);
  const char first = name[0];
  if (!is_link_name_char(first) || (first >= '0' && first <= '9') || first == '-' || first == ' ')
    return "does not start with a letter or '_'";
  for (const char c : name)
    if (!is_link_name_char(c))
      return "has a character other than letters, digits, '_', '-' and ' '";
  return "";
}

int Skeleton::find(std::string_view name) const {
  for (int i = 0; i < size(); ++i)
    if (links[i].name == name)
      return i;
  return -1;
}

int Skeleton::require(std::string_view name, std::string_view who) const {
  const int i = find(name);
  if (i < 0)
    throw Error(std::string(who) + ": the skeleton has no link '" + std::string(name) + "'");
  return i;
}

void Skeleton::validate() const {
  if (links.empty())
    throw Error("skeleton: no links");
  std::set<std::string, std::less<>> names;
  for (int i = 0; i < size(); ++i) {
    const Link& l = links[i];
    const std::string what = "skeleton: link " + std::to_string(i) + " '" + l.name + "'";
    if (l.name.empty())
      throw Error("skeleton: link " + std::to_string(i) + " has no name");
    if (const std::string problem = link_name_problem(l.name); !problem.empty())
      throw Error(what + ": the name " + problem);
    if (!names.insert(l.name).second)
      throw Error(what + ": the name repeats");
    if (i == 0 ? l.parent != -1 : (l.parent < 0 || l.parent >= i))
      throw Error(what + ": parent " + std::to_string(l.parent) +
                  (i == 0 ? " (the root must have parent -1)" : " does not precede it"));
    if (!l.joint_rest_m.allFinite() || !l.tip_rest_m.allFinite() || !std::isfinite(l.radius_m))
      throw Error(what + ": a value is not finite");
    if (!(l.length_m() > 0))
      throw Error(what + ": zero length");
    if (l.radius_m < 0)
      throw Error(what + ": negative radius");
  }
}

Pose Pose::rest(const Skeleton& skeleton) {
  Pose p;
  p.root_position_m =
      skeleton.links.empty() ? Eigen::Vector3d::Zero() : skeleton.links[0].joint_rest_m;
  p.local_rotations.assign(skeleton.links.size(), Eigen::Quaterniond::Identity());
  return p;
}

std::vector<Eigen::Quaterniond> global_rotations(const Skeleton& skeleton, const Pose& pose) {
  if (pose.local_rotations.size() != skeleton.links.size())
    throw Error("pose: " + std::to_string(pose.local_rotations.size()) + " rotations for " +
                std::to_string(skeleton.links.size()) + " links");
  std::vector<Eigen::Quaterniond> global(skeleton.links.size());
  for (int i = 0; i < skeleton.size(); ++i) {
    const int p = skeleton.links[i].parent;
    global[i] =
        (p < 0 ? pose.local_rotations[i] : global[p] * pose.local_rotations[i]).normalized();
  }
  return global;
}

std::vector<Eigen::Quaterniond> local_from_global(const Skeleton& skeleton,
                                                  const std::vector<Eigen::Quaterniond>& global) {
  std::vector<Eigen::Quaterniond> local(global.size());
  for (int i = 0; i < skeleton.size(); ++i) {
    const int p = skeleton.links[i].parent;
    local[i] = (p < 0 ? global[i] : global[p].conjugate() * global[i]).normalized();
  }
  return local;
}

std::vector<Eigen::Isometry3d> forward_kinematics(const Skeleton& skeleton, const Pose& pose) {
  const std::vector<Eigen::Quaterniond> global = global_rotations(skeleton, pose);
  std::vector<Eigen::Vector3d> joint(skeleton.links.size());
  std::vector<Eigen::Isometry3d> t(skeleton.links.size());
  for (int i = 0; i < skeleton.size(); ++i) {
    const Link& l = skeleton.links[i];
    if (l.parent < 0) {
      joint[i] = pose.root_position_m;
    } else {
      const Link& p = skeleton.links[l.parent];
      joint[i] = joint[l.parent] + global[l.parent] * (l.joint_rest_m - p.joint_rest_m);
    }
    // T(p) = R (p - joint_rest) + joint
    t[i].linear() = global[i].toRotationMatrix();
    t[i].translation() = joint[i] - t[i].linear() * l.joint_rest_m;
  }
  return t;
}

std::vector<Eigen::Vector3d> joint_positions(const Skeleton& skeleton,
                                             const std::vector<Eigen::Isometry3d>& transforms) {
  std::vector<Eigen::Vector3d> j(skeleton.links.size());
  for (int i = 0; i < skeleton.size(); ++i)
    j[i] = transforms[i] * skeleton.links[i].joint_rest_m;
  return j;
}

}  // namespace ti::core
