#include "skeleton_file.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <set>

#include "core/error.h"
#include "document.h"
#include "field_reader.h"
#include "file.h"

namespace ti::io {

namespace {

cv::FileStorage open_json(const std::string& text, std::string_view name) {
  cv::FileStorage fs = open_document(text, name, Syntax::kJson, "not valid JSON");
  if (!fs.root().isMap())
    throw core::Error(std::string(name) + ": the file must be a JSON object");
  return fs;
}

void check_version(const FieldReader& rd, const cv::FileNode& root, const char* key, int version) {
  const int v = rd.integer(root, key, key, 0, 1 << 20);
  if (v != version)
    rd.fail(key, "unsupported version " + std::to_string(v) + " (this build reads " +
                     std::to_string(version) + ")");
}

Eigen::Vector3d vector3(const FieldReader& rd, const cv::FileNode& node, const char* key,
                        const std::string& path) {
  const std::vector<double> v = rd.numbers(node, key, path, 3, "x, y, z in metres");
  return {v[0], v[1], v[2]};
}

cv::FileStorage writer() {
  return cv::FileStorage(
      ".json", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_JSON);
}

void write_numbers(cv::FileStorage& fs, const char* key, std::initializer_list<double> values) {
  fs << key << "[:";
  for (const double v : values)
    fs << v;
  fs << "]";
}

}  // namespace

core::Skeleton parse_skeleton_json(const std::string& text, std::string_view name) {
  const FieldReader rd(name);
  cv::FileStorage fs = open_json(text, name);
  const cv::FileNode root = fs.root();
  check_keys(rd, root, "", {"skeleton_version", "links"});
  check_version(rd, root, "skeleton_version", kSkeletonFileVersion);
  const cv::FileNode links = rd.require(root, "links", "links");
  if (!links.isSeq() || links.size() == 0)
    rd.fail("links", "expected a non-empty sequence of links, found " + type_name(links));
  core::Skeleton skeleton;
  for (int i = 0; i < int(links.size()); ++i) {
    const std::string path = "links[" + std::to_string(i) + "]";
    const cv::FileNode n = links[i];
    if (!n.isMap())
      rd.fail(path, "expected an object, found " + type_name(n));
    check_keys(rd, n, path, {"name", "parent", "joint", "tip", "radius"});
    core::Link link;
    link.name = rd.string(n, "name", path + ".name");
    if (const std::string problem = core::link_name_problem(link.name); !problem.empty())
      rd.fail(path + ".name",
              "'" + link.name + "' " + problem + " (a link's name is a key of the pose file)");
    if (skeleton.find(link.name) >= 0)
      rd.fail(path + ".name", "'" + link.name + "' names an earlier link too");
    const cv::FileNode parent = n["parent"];
    const bool is_root = parent.empty() || parent.isNone() ||
                         (parent.isString() && static_cast<std::string>(parent).empty());
    if (i == 0 && !is_root)
      rd.fail(path + ".parent", "the first link is the root and has no parent");
    if (i > 0) {
      if (is_root)
        rd.fail(path + ".parent", "missing: only the first link is the root");
      const std::string p = rd.string(n, "parent", path + ".parent");
      link.parent = skeleton.find(p);
      if (link.parent < 0)
        rd.fail(path + ".parent",
                "'" + p + "' is not an earlier link (parents come before their children)");
    }
    link.joint_rest_m = vector3(rd, n, "joint", path + ".joint");
    link.tip_rest_m = vector3(rd, n, "tip", path + ".tip");
    if (!(link.length_m() > 0))
      rd.fail(path + ".tip", "the tip is at the joint (a link needs a length)");
    link.radius_m = rd.number(n, "radius", path + ".radius");
    if (!(link.radius_m > 0))
      rd.fail(path + ".radius", "must be positive (metres)");
    skeleton.links.push_back(std::move(link));
  }
  try {
    skeleton.validate();
  } catch (const core::Error& e) {
    throw core::Error(std::string(name) + ": " + e.what());
  }
  return skeleton;
}

core::Skeleton load_skeleton(const std::filesystem::path& path) {
  return parse_skeleton_json(read_file(path, "skeleton file"), path.string());
}

std::string write_skeleton_json(const core::Skeleton& skeleton) {
  skeleton.validate();
  cv::FileStorage fs = writer();
  fs << "skeleton_version" << kSkeletonFileVersion;
  fs << "links"
     << "[";
  for (const core::Link& l : skeleton.links) {
    fs << "{"
       << "name" << l.name;
    if (l.parent >= 0)
      fs << "parent" << skeleton.links[l.parent].name;
    write_numbers(fs, "joint", {l.joint_rest_m.x(), l.joint_rest_m.y(), l.joint_rest_m.z()});
    write_numbers(fs, "tip", {l.tip_rest_m.x(), l.tip_rest_m.y(), l.tip_rest_m.z()});
    fs << "radius" << l.radius_m << "}";
  }
  fs << "]";
  return fs.releaseAndGetString();
}

core::Pose parse_pose_json(const std::string& text, std::string_view name,
                           const core::Skeleton& skeleton) {
  const FieldReader rd(name);
  cv::FileStorage fs = open_json(text, name);
  const cv::FileNode root = fs.root();
  check_keys(rd, root, "", {"pose_version", "root_position", "rotations"});
  check_version(rd, root, "pose_version", kPoseFileVersion);
  core::Pose pose = core::Pose::rest(skeleton);
  pose.root_position_m = vector3(rd, root, "root_position", "root_position");
  const cv::FileNode rotations = root["rotations"];
  if (!rotations.empty() && !rotations.isNone()) {
    if (!rotations.isMap())
      rd.fail("rotations", "expected an object of link names, found " + type_name(rotations));
    std::set<std::string> seen;
    for (const std::string& link : rotations.keys()) {
      const std::string path = "rotations." + link;
      const int i = skeleton.find(link);
      if (i < 0)
        rd.fail(path, "the skeleton has no link '" + link + "'");
      if (!seen.insert(link).second)
        rd.fail(path, "given twice");
      const std::vector<double> q =
          rd.numbers(rotations, link.c_str(), path, 4, "a unit quaternion w, x, y, z");
      const Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
      if (std::abs(r.norm() - 1.0) > 1e-3)
        rd.fail(path, "not a unit quaternion (norm " + std::to_string(r.norm()) + ")");
      pose.local_rotations[i] = r.normalized();
    }
  }
  return pose;
}

core::Pose load_pose(const std::filesystem::path& path, const core::Skeleton& skeleton) {
  return parse_pose_json(read_file(path, "pose file"), path.string(), skeleton);
}

std::string write_pose_json(const core::Skeleton& skeleton, const core::Pose& pose) {
  if (pose.local_rotations.size() != skeleton.links.size())
    throw core::Error("pose: " + std::to_string(pose.local_rotations.size()) +
                      " rotations for a skeleton of " + std::to_string(skeleton.links.size()) +
                      " links");
  cv::FileStorage fs = writer();
  fs << "pose_version" << kPoseFileVersion;
  write_numbers(fs, "root_position",
                {pose.root_position_m.x(), pose.root_position_m.y(), pose.root_position_m.z()});
  fs << "rotations"
     << "{";
  for (int i = 0; i < skeleton.size(); ++i) {
    const Eigen::Quaterniond& q = pose.local_rotations[i];
    write_numbers(fs, skeleton.links[i].name.c_str(), {q.w(), q.x(), q.y(), q.z()});
  }
  fs << "}";
  return fs.releaseAndGetString();
}

}  // namespace ti::io
