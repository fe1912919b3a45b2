#include "bvh_skeleton.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"

namespace ti::skeleton {

using Eigen::Vector3d;

namespace {

// A link name for a BVH joint's (core::link_name_problem()): each character other than a letter,
// a digit, '_', '-' or ' ' becomes '_' ("mixamorig:Hips" is "mixamorig_Hips"), '_' goes before
// one that does not start with a letter or '_', and it is cut at 64 bytes. Two joints whose names
// become one are an error (the name repeats).
std::string link_name(const std::string& joint) {
  std::string name;
  for (const char c : joint)
    name += core::is_link_name_char(c) ? c : '_';
  if (name.empty() || !core::link_name_problem(name.substr(0, 1)).empty())
    name = "_" + name;
  name.resize(std::min(name.size(), core::kMaxLinkNameBytes));
  return name;
}

}  // namespace

// Long as one piece: counts, joints, root, links and parents, each from the ones before.
core::Skeleton skeleton_from_bvh(const io::BvhClip& clip, const BvhSkeletonOptions& options) {
  const std::string what = "skeleton from BVH clip '" + clip.name + "'";
  io::check_clip(clip);
  if (!(options.default_radius_ratio > 0) || !std::isfinite(options.default_radius_ratio))
    throw core::Error(what + ": default_radius_ratio " +
                      std::to_string(options.default_radius_ratio) + " must be positive");
  if (!(options.min_radius_m > 0) || !(options.max_radius_m >= options.min_radius_m) ||
      !std::isfinite(options.max_radius_m))
    throw core::Error(what + ": the radius range [" + std::to_string(options.min_radius_m) + ", " +
                      std::to_string(options.max_radius_m) + "] m must be positive and not empty");
  const io::BvhUnit unit =
      options.unit == io::BvhUnit::kAuto ? io::detect_unit(clip) : options.unit;
  const double metres = io::metres_per_unit(unit);
  const std::vector<Eigen::Isometry3d> rest = clip.rest_transforms();
  const int n = static_cast<int>(clip.joints.size());

  // Descendant counts (parents precede children) and main children.
  std::vector<int> descendants(n, 0);
  for (int j = n - 1; j > 0; --j)
    descendants[clip.joints[j].parent] += descendants[j] + 1;
  std::vector<int> main_child(n, -1);
  for (int j = 1; j < n; ++j) {
    int& m = main_child[clip.joints[j].parent];
    if (m < 0 || descendants[j] > descendants[m])
      m = j;  // strictly more: ties keep the first child
  }

  // Joints and tips in metres; which joints are links.
  std::vector<Vector3d> joint(n), tip(n);
  std::vector<bool> is_link(n, false);
  for (int j = 0; j < n; ++j) {
    joint[j] = rest[j].translation() * metres;
    std::optional<Vector3d> t;
    if (main_child[j] >= 0)
      t = rest[main_child[j]].translation();
    else if (clip.joints[j].end_site)
      t = rest[j] * *clip.joints[j].end_site;
    if (!t)
      continue;
    tip[j] = *t * metres;
    is_link[j] = (tip[j] - joint[j]).norm() >= kBvhMinLinkLengthM;
  }

  // The root link: the first link down the main children from the root joint, else the first.
  int root = -1;
  for (int k = 0; k >= 0 && root < 0; k = main_child[k])
    if (is_link[k])
      root = k;
  if (root < 0) {
    const auto first = std::find(is_link.begin(), is_link.end(), true);
    if (first == is_link.end())
      throw core::Error(what +
                        ": no link of non-zero length (every joint with children or an "
                        "End Site is less than 1 mm from its tip)");
    root = static_cast<int>(first - is_link.begin());
  }

  // The root link first, then the others in file order; parents: the nearest ancestor that is a
  // link, else the root link.
  std::vector<int> link_of(n, -1);
  std::vector<int> order = {root};
  for (int j = 0; j < n; ++j)
    if (is_link[j] && j != root)
      order.push_back(j);
  for (size_t i = 0; i < order.size(); ++i)
    link_of[order[i]] = static_cast<int>(i);
  core::Skeleton skeleton;
  for (const int j : order) {
    core::Link l;
    l.name = link_name(clip.joints[j].name);
    if (j != root) {
      l.parent = 0;
      for (int a = clip.joints[j].parent; a >= 0; a = clip.joints[a].parent)
        if (is_link[a]) {
          l.parent = link_of[a];
          break;
        }
    }
    l.joint_rest_m = joint[j];
    l.tip_rest_m = tip[j];
    l.radius_m = std::clamp(options.default_radius_ratio * l.length_m(), options.min_radius_m,
                            options.max_radius_m);
    skeleton.links.push_back(std::move(l));
  }
  try {
    skeleton.validate();
  } catch (const core::Error& e) {
    throw core::Error(what + ": " + e.what());
  }
  return skeleton;
}

}  // namespace ti::skeleton
