#include "rig_file.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "document.h"
#include "field_reader.h"
#include "file.h"

namespace ti::io {

using core::Camera;
using core::CameraRole;
using core::Cluster;
using core::Error;
using core::kCameraRoles;
using core::kCamerasPerCluster;
using core::Rig;
using core::Trigger;

namespace {

Camera read_camera(const FieldReader& rd, const cv::FileNode& node, const std::string& path) {
  Camera cam;
  cam.width = rd.integer(node, "width", path + ".width", 1, 65535);
  cam.height = rd.integer(node, "height", path + ".height", 1, 65535);
  cam.intrinsics.fx = rd.number(node, "fx", path + ".fx");
  cam.intrinsics.fy = rd.number(node, "fy", path + ".fy");
  cam.intrinsics.cx = rd.number(node, "cx", path + ".cx");
  cam.intrinsics.cy = rd.number(node, "cy", path + ".cy");
  if (cam.intrinsics.fx <= 0)
    rd.fail(path + ".fx", "focal length must be positive");
  if (cam.intrinsics.fy <= 0)
    rd.fail(path + ".fy", "focal length must be positive");
  const auto d = rd.numbers(node, "distortion", path + ".distortion", 5, "k1 k2 p1 p2 k3");
  cam.distortion = {d[0], d[1], d[2], d[3], d[4]};
  const auto r = rd.numbers(node, "rotation", path + ".rotation", 9, "3x3 row-major");
  cam.extrinsics.rotation = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>(r.data());
  const auto t = rd.numbers(node, "translation", path + ".translation", 3, "x y z metres");
  cam.extrinsics.translation_m = Eigen::Vector3d(t[0], t[1], t[2]);
  if (!core::is_rotation(cam.extrinsics.rotation)) {
    const Eigen::Matrix3d& m = cam.extrinsics.rotation;
    std::ostringstream os;
    os << "not a rotation (max |R^T R - I| = "
       << (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff()
       << ", det = " << m.determinant() << ")";
    rd.fail(path + ".rotation", os.str());
  }
  return cam;
}

Cluster read_cluster(const FieldReader& rd, const cv::FileNode& node, const std::string& path) {
  if (!node.isMap())
    rd.fail(path, "expected a map, found " + type_name(node));
  check_keys(rd, node, path, {"id", "trigger", "cameras"});
  Cluster cl;
  cl.id = rd.integer(node, "id", path + ".id", 0, 255);
  const cv::FileNode trig = node["trigger"];
  if (!trig.empty() && !trig.isNone()) {
    if (!trig.isMap())
      rd.fail(path + ".trigger", "expected a map, found " + type_name(trig));
    check_keys(rd, trig, path + ".trigger", {"mode", "source"});
    cl.trigger = Trigger{rd.integer(trig, "mode", path + ".trigger.mode", 0, 15),
                         rd.integer(trig, "source", path + ".trigger.source", 0, 3)};
  }
  const std::string cams_path = path + ".cameras";
  const cv::FileNode cams = rd.require(node, "cameras", cams_path);
  if (!cams.isSeq())
    rd.fail(cams_path, "expected a sequence, found " + type_name(cams));
  if (cams.size() != kCamerasPerCluster)
    rd.fail(cams_path, "expected 4 cameras (reference, second, third, colour), found " +
                           std::to_string(cams.size()));
  std::array<bool, kCamerasPerCluster> seen{};
  for (int i = 0; i < kCamerasPerCluster; ++i) {
    const std::string cpath = cams_path + "[" + std::to_string(i) + "]";
    const cv::FileNode cn = cams[i];
    if (!cn.isMap())
      rd.fail(cpath, "expected a map, found " + type_name(cn));
    check_keys(rd, cn, cpath,
               {"role", "guid", "width", "height", "fx", "fy", "cx", "cy", "distortion", "rotation",
                "translation"});
    const std::string role_str = rd.string(cn, "role", cpath + ".role");
    const auto role = core::role_from_name(role_str);
    if (!role)
      rd.fail(cpath + ".role",
              "unknown role '" + role_str + "' (expected reference, second, third or colour)");
    const int r = static_cast<int>(*role);
    if (seen[r])
      rd.fail(cpath + ".role", "duplicate role '" + role_str + "'");
    seen[r] = true;
    cl.cameras[r] = read_camera(rd, cn, cpath);
    const cv::FileNode guid = cn["guid"];
    if (!guid.empty() && !guid.isNone())
      cl.guids[r] = rd.string(cn, "guid", cpath + ".guid");
  }
  return cl;
}

core::Workspace read_workspace(const FieldReader& rd, const cv::FileNode& node) {
  if (!node.isMap())
    rd.fail("workspace", "expected a map of min and max, found " + type_name(node));
  check_keys(rd, node, "workspace", {"min", "max"});
  const auto lo = rd.numbers(node, "min", "workspace.min", 3, "x y z metres");
  const auto hi = rd.numbers(node, "max", "workspace.max", 3, "x y z metres");
  core::Workspace w{Eigen::Vector3d(lo[0], lo[1], lo[2]), Eigen::Vector3d(hi[0], hi[1], hi[2])};
  if (!(w.min_m.array() < w.max_m.array()).all())
    rd.fail("workspace", "min must be below max on every axis");
  return w;
}

void write_numbers(cv::FileStorage& fs, const char* key, const double* v, int n) {
  fs << key << "[:";
  for (int i = 0; i < n; ++i)
    fs << v[i];
  fs << "]";
}

}  // namespace

Rig parse_rig(const std::string& yaml_text, std::string_view name) {
  const FieldReader rd(name);
  // (OpenCV recognises YAML text in memory only by its directive: open_document() adds it when
  // a hand-written file lacks it.)
  cv::FileStorage fs = open_document(yaml_text, name, Syntax::kYaml, "not a valid YAML rig file");
  try {
    const cv::FileNode root = fs.root();
    if (!root.isMap())
      throw Error(std::string(name) + ": the rig file must be a map of rig_version and clusters");
    check_keys(rd, root, "", {"rig_version", "clusters", "workspace"});
    const int version = rd.integer(root, "rig_version", "rig_version", 0, 1 << 20);
    if (version != kRigFileVersion)
      rd.fail("rig_version", "unsupported version " + std::to_string(version) +
                                 " (this build reads " + std::to_string(kRigFileVersion) + ")");
    const cv::FileNode clusters = rd.require(root, "clusters", "clusters");
    if (!clusters.isSeq())
      rd.fail("clusters", "expected a sequence, found " + type_name(clusters));
    if (clusters.size() == 0)
      rd.fail("clusters", "the rig has no cluster");
    Rig rig;
    std::set<int> ids;
    for (int i = 0; i < static_cast<int>(clusters.size()); ++i) {
      const std::string path = "clusters[" + std::to_string(i) + "]";
      Cluster cl = read_cluster(rd, clusters[i], path);
      if (!ids.insert(cl.id).second)
        rd.fail(path + ".id", "duplicate cluster id " + std::to_string(cl.id));
      rig.clusters.push_back(std::move(cl));
    }
    const cv::FileNode ws = root["workspace"];
    if (!ws.empty() && !ws.isNone())
      rig.workspace = read_workspace(rd, ws);
    return rig;
  } catch (const cv::Exception& e) {
    throw Error(std::string(name) + ": not a valid YAML rig file: " + e.msg);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenCV's YAML parser lets the standard library's exceptions through (a key with no name
    // after an indented one throws std::length_error).
    throw Error(std::string(name) + ": not a valid YAML rig file (" + e.what() + ")");
  }
}

Rig load_rig(const std::filesystem::path& path) {
  return parse_rig(read_file(path, "rig file"), path.string());
}

namespace {

// Writes the rig without checking it.
std::string write_yaml(const Rig& rig) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "rig_version" << kRigFileVersion;
  fs << "clusters"
     << "[";
  for (const Cluster& cl : rig.clusters) {
    fs << "{"
       << "id" << cl.id;
    if (cl.trigger)
      fs << "trigger"
         << "{"
         << "mode" << cl.trigger->mode << "source" << cl.trigger->source << "}";
    fs << "cameras"
       << "[";
    for (CameraRole role : kCameraRoles) {
      const Camera& cam = cl.camera(role);
      fs << "{"
         << "role" << std::string(core::role_name(role));
      const std::string& guid = cl.guids[static_cast<int>(role)];
      if (!guid.empty())
        fs << "guid" << guid;
      fs << "width" << cam.width << "height" << cam.height;
      fs << "fx" << cam.intrinsics.fx << "fy" << cam.intrinsics.fy;
      fs << "cx" << cam.intrinsics.cx << "cy" << cam.intrinsics.cy;
      const auto d = cam.distortion.coefficients();
      write_numbers(fs, "distortion", d.data(), 5);
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = cam.extrinsics.rotation;
      write_numbers(fs, "rotation", r.data(), 9);
      write_numbers(fs, "translation", cam.extrinsics.translation_m.data(), 3);
      fs << "}";
    }
    fs << "]"
       << "}";
  }
  fs << "]";
  if (rig.workspace) {
    fs << "workspace"
       << "{";
    write_numbers(fs, "min", rig.workspace->min_m.data(), 3);
    write_numbers(fs, "max", rig.workspace->max_m.data(), 3);
    fs << "}";
  }
  return fs.releaseAndGetString();
}

}  // namespace

// One rule set: a rig is valid exactly when the file it makes loads.
void validate_rig(const Rig& rig, std::string_view name) {
  parse_rig(write_yaml(rig), name);
}

std::string rig_to_yaml(const Rig& rig) {
  std::string text = write_yaml(rig);
  parse_rig(text, "rig");
  return text;
}

void save_rig(const Rig& rig, const std::filesystem::path& path) {
  const std::string text = rig_to_yaml(rig);
  // Write next to the target and rename, so a failure never leaves a half-written rig file.
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw Error(path.string() + ": cannot write the rig file");
    out << text;
    out.close();
    if (!out) {
      std::filesystem::remove(tmp, ec);
      throw Error(path.string() + ": write error");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw Error(path.string() + ": cannot write the rig file: " + why);
  }
}

}  // namespace ti::io
