#include "makehuman.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "io/document.h"
#include "io/file.h"

namespace ti::studio {

namespace {

using V3 = Eigen::Vector3d;

std::string read_text(const std::filesystem::path& path) {
  return io::read_file(path, "MakeHuman file");
}

void append_utf8(std::string& out, unsigned cp) {
  if (cp < 0x80) {
    out += char(cp);
  } else if (cp < 0x800) {
    out += char(0xC0 | (cp >> 6));
    out += char(0x80 | (cp & 0x3F));
  } else {
    out += char(0xE0 | (cp >> 12));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  }
}

// Prepares JSON text for OpenCV's reader, which has no `null`, no \uXXXX escapes and reads
// integers into 32 bits: bare nulls become "", \u escapes become UTF-8 (surrogate halves '?'),
// and integers of more than 9 digits are refused. (Its nesting is checked apart, as that of
// every file the project reads with OpenCV: io/document.h.)
std::string prepare_json(const std::string& json, const std::filesystem::path& path) {
  std::string out;
  out.reserve(json.size());
  bool in_string = false;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\' && i + 1 < json.size()) {
        if (json[i + 1] == 'u' && i + 5 < json.size()) {
          unsigned cp = 0;
          auto r = std::from_chars(json.data() + i + 2, json.data() + i + 6, cp, 16);
          if (r.ec != std::errc() || r.ptr != json.data() + i + 6)
            throw core::Error(path.string() + ": a bad \\u escape in a string");
          append_utf8(out, cp >= 0xD800 && cp < 0xE000 ? unsigned('?') : cp);
          i += 5;
          continue;
        }
        out += c;
        out += json[++i];
        continue;
      }
      if (c == '"')
        in_string = false;
      out += c;
      continue;
    }
    if (c == '"')
      in_string = true;
    if (c >= '0' && c <= '9') {
      std::size_t j = i;
      while (j < json.size() && json[j] >= '0' && json[j] <= '9')
        ++j;
      const bool integer = j >= json.size() || (json[j] != '.' && json[j] != 'e' && json[j] != 'E');
      if (integer && j - i > 9)
        throw core::Error(path.string() + ": the integer " + json.substr(i, j - i) +
                          " is too large");
      out.append(json, i, j - i);
      i = j - 1;
      continue;
    }
    if (json.compare(i, 4, "null") == 0) {
      out += "\"\"";
      i += 3;
      continue;
    }
    out += c;
  }
  return out;
}

cv::FileStorage open_json(const std::filesystem::path& path) {
  return io::open_document(prepare_json(read_text(path), path), path.string(), io::Syntax::kJson,
                           "not valid JSON");
}

// Throws core::Error naming `path` unless `n` is an integer node in [0, size).
int index_node(const cv::FileNode& n, int size, const std::filesystem::path& path,
               const std::string& what) {
  if (!n.isInt())
    throw core::Error(path.string() + ": " + what + ": a vertex index must be an integer");
  const int v = int(n);
  if (v < 0 || v >= size)
    throw core::Error(path.string() + ": " + what + " lists vertex " + std::to_string(v) +
                      ", which base.obj does not have");
  return v;
}

struct Obj {
  std::vector<V3> positions;
  std::vector<std::array<int, 3>> triangles;  // group `body` only, indices into positions
};

Obj read_obj(const std::filesystem::path& path) {
  const std::string text = read_text(path);
  Obj obj;
  bool body = false;
  std::size_t line_no = 0, pos = 0;
  auto fail = [&](const std::string& what) {
    throw core::Error(path.string() + ":" + std::to_string(line_no) + ": " + what);
  };
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos)
      end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r')
      line.remove_suffix(1);
    if (line.size() < 2)
      continue;
    // Any blank after the keyword.
    const bool blank = line.size() > 1 && (line[1] == ' ' || line[1] == '\t');
    if (line[0] == 'v' && blank) {
      V3 v;
      const char* p = line.data() + 2;
      const char* e = line.data() + line.size();
      for (int k = 0; k < 3; ++k) {
        while (p < e && *p == ' ')
          ++p;
        auto r = std::from_chars(p, e, v[k]);
        if (r.ec != std::errc())
          fail("a vertex needs three numbers");
        p = r.ptr;
      }
      obj.positions.push_back(v);
    } else if (line.starts_with("g ")) {
      body = line.substr(2) == "body";
    } else if (line.starts_with("f ") && body) {
      std::vector<int> idx;
      const char* p = line.data() + 2;
      const char* e = line.data() + line.size();
      while (p < e) {
        while (p < e && *p == ' ')
          ++p;
        if (p >= e)
          break;
        int i = 0;
        auto r = std::from_chars(p, e, i);
        if (r.ec != std::errc() || i < 1 || i > int(obj.positions.size()))
          fail("a face refers to a vertex that does not exist");
        idx.push_back(i - 1);
        p = r.ptr;
        while (p < e && *p != ' ')
          ++p;  // skip /vt/vn
      }
      if (idx.size() < 3)
        fail("a face needs three vertices");
      for (std::size_t k = 1; k + 1 < idx.size(); ++k)
        obj.triangles.push_back({idx[0], idx[k], idx[k + 1]});
    }
  }
  if (obj.triangles.empty())
    throw core::Error(path.string() + ": no faces in group 'body'");
  return obj;
}

// Studio link of MakeHuman bones; other bones take their nearest mapped ancestor's link.
const std::map<std::string, std::string>& bone_links() {
  static const std::map<std::string, std::string> m = [] {
    std::map<std::string, std::string> x = {
        {"root", "pelvis"},   {"spine05", "pelvis"}, {"spine04", "spine"}, {"spine03", "spine"},
        {"spine02", "chest"}, {"spine01", "chest"},  {"neck01", "neck"},   {"neck02", "neck"},
        {"neck03", "neck"},   {"head", "head"},
    };
    for (const char* s : {"L", "R"}) {
      const std::string side = s, suffix = side == "L" ? "_l" : "_r";
      x["pelvis." + side] = "pelvis";
      x["clavicle." + side] = "chest";
      x["breast." + side] = "chest";
      x["shoulder01." + side] = "upper_arm" + suffix;
      x["upperarm01." + side] = "upper_arm" + suffix;
      x["upperarm02." + side] = "upper_arm" + suffix;
      x["lowerarm01." + side] = "forearm" + suffix;
      x["lowerarm02." + side] = "forearm" + suffix;
      x["wrist." + side] = "hand" + suffix;
      x["upperleg01." + side] = "thigh" + suffix;
      x["upperleg02." + side] = "thigh" + suffix;
      x["lowerleg01." + side] = "shin" + suffix;
      x["lowerleg02." + side] = "shin" + suffix;
      x["foot." + side] = "foot" + suffix;
    }
    return x;
  }();
  return m;
}

}  // namespace

// Long as one piece: one pass from the files to the body, each stage feeding the next.
LoadedBody load_makehuman(const std::filesystem::path& dir) {
  const auto obj_path = dir / "base.obj", skel_path = dir / "default.mhskel",
             weights_path = dir / "default_weights.mhw";
  const Obj obj = read_obj(obj_path);
  constexpr double kMetresPerUnit = 0.1;  // MakeHuman works in decimetres

  // Joints and bones.
  struct Bone {
    std::string parent;
    V3 head, tail;
  };
  std::unordered_map<std::string, V3> joints;
  std::unordered_map<std::string, Bone> bones;
  try {
    cv::FileStorage skel = open_json(skel_path);
    const cv::FileNode joint_map = skel["joints"], bone_map = skel["bones"];
    if (!joint_map.isMap() || !bone_map.isMap())
      throw core::Error(skel_path.string() + ": needs the maps 'joints' and 'bones'");
    for (const cv::FileNode& j : joint_map) {
      if (!j.isSeq())
        throw core::Error(skel_path.string() + ": joint '" + j.name() + "' is not a list");
      V3 sum = V3::Zero();
      int n = 0;
      for (const cv::FileNode& i : j) {
        sum += obj.positions[index_node(i, int(obj.positions.size()), skel_path,
                                        "joint '" + j.name() + "'")];
        ++n;
      }
      if (n)
        joints[j.name()] = sum / n * kMetresPerUnit;
    }
    for (const cv::FileNode& b : bone_map) {
      if (!b.isMap() || !b["head"].isString() || !b["tail"].isString())
        throw core::Error(skel_path.string() + ": bone '" + b.name() +
                          "' needs string fields head and tail");
      const std::string h = b["head"], t = b["tail"];
      if (!joints.count(h) || !joints.count(t))
        throw core::Error(skel_path.string() + ": bone '" + b.name() + "' has an unknown joint");
      const std::string parent = b["parent"].isString() ? std::string(b["parent"]) : "";
      bones[b.name()] = {parent, joints[h], joints[t]};
    }
  } catch (const cv::Exception& e) {
    throw core::Error(skel_path.string() + ": unexpected structure: " + e.err);
  }
  auto bone = [&](const std::string& name) -> const Bone& {
    auto it = bones.find(name);
    if (it == bones.end())
      throw core::Error(skel_path.string() + ": no bone '" + name + "'");
    return it->second;
  };

  // Put the feet on the floor and the pelvis over the origin.
  double min_y = 1e30;
  for (const auto& t : obj.triangles)
    for (int i : t)
      min_y = std::min(min_y, obj.positions[i].y() * kMetresPerUnit);
  const V3 hips = 0.5 * (bone("upperleg01.L").head + bone("upperleg01.R").head);
  const V3 shift(-hips.x(), -min_y, -hips.z());

  // The 17 links.
  LoadedBody out;
  auto& L = out.skeleton.links;
  auto add = [&](const char* name, int parent, const V3& joint, const V3& tip, double radius) {
    core::Link l;
    l.name = name;
    l.parent = parent;
    l.joint_rest_m = joint + shift;
    l.tip_rest_m = tip + shift;
    l.radius_m = radius;
    L.push_back(l);
    return int(L.size()) - 1;
  };
  const V3 pelvis_joint(0, hips.y(), hips.z());
  const int pelvis = add("pelvis", -1, pelvis_joint, bone("spine04").head, 0.15);
  const int spine = add("spine", pelvis, bone("spine04").head, bone("spine02").head, 0.13);
  const int chest = add("chest", spine, bone("spine02").head, bone("neck01").head, 0.15);
  const int neck = add("neck", chest, bone("neck01").head, bone("head").head, 0.055);
  add("head", neck, bone("head").head, bone("head").tail, 0.10);
  for (const char* s : {"L", "R"}) {
    const std::string side = s;
    const bool left = side == "L";
    const int ua = add(left ? "upper_arm_l" : "upper_arm_r", chest, bone("upperarm01." + side).head,
                       bone("lowerarm01." + side).head, 0.048);
    const int fa = add(left ? "forearm_l" : "forearm_r", ua, bone("lowerarm01." + side).head,
                       bone("wrist." + side).head, 0.04);
    add(left ? "hand_l" : "hand_r", fa, bone("wrist." + side).head, bone("finger3-3." + side).tail,
        0.035);
  }
  for (const char* s : {"L", "R"}) {
    const std::string side = s;
    const bool left = side == "L";
    const int th = add(left ? "thigh_l" : "thigh_r", pelvis, bone("upperleg01." + side).head,
                       bone("lowerleg01." + side).head, 0.08);
    const int sh = add(left ? "shin_l" : "shin_r", th, bone("lowerleg01." + side).head,
                       bone("foot." + side).head, 0.055);
    add(left ? "foot_l" : "foot_r", sh, bone("foot." + side).head, bone("toe3-3." + side).tail,
        0.04);
  }
  try {
    out.skeleton.validate();
  } catch (const core::Error& e) {
    throw core::Error(skel_path.string() + ": " + e.what());
  }

  // Bone -> link through the nearest mapped ancestor.
  auto link_of_bone = [&](std::string name) {
    for (int depth = 0; depth < 64 && !name.empty(); ++depth) {
      auto m = bone_links().find(name);
      if (m != bone_links().end())
        return out.skeleton.find(m->second);
      auto b = bones.find(name);
      if (b == bones.end())
        break;
      name = b->second.parent;
    }
    return -1;
  };

  // Compact the vertices the skin uses.
  std::vector<int> remap(obj.positions.size(), -1);
  BodyMesh& body = out.body;
  for (const auto& t : obj.triangles) {
    std::array<int, 3> tri;
    for (int k = 0; k < 3; ++k) {
      int& r = remap[t[k]];
      if (r < 0) {
        r = int(body.rest_positions.size());
        body.rest_positions.push_back((obj.positions[t[k]] * kMetresPerUnit + shift).cast<float>());
      }
      tri[k] = r;
    }
    body.triangles.push_back(tri);
  }
  const std::size_t n = body.rest_positions.size();

  // Weights per link.
  std::vector<std::array<float, 17>> w(n);
  for (auto& a : w)
    a.fill(0.0f);
  try {
    cv::FileStorage wf = open_json(weights_path);
    const cv::FileNode weight_map = wf["weights"];
    if (!weight_map.isMap() || weight_map.empty())
      throw core::Error(weights_path.string() + ": needs a non-empty map 'weights'");
    for (const cv::FileNode& b : weight_map) {
      const int link = link_of_bone(b.name());
      if (link < 0)
        continue;
      if (!b.isSeq())
        throw core::Error(weights_path.string() + ": bone '" + b.name() + "' is not a list");
      for (const cv::FileNode& pair : b) {
        if (!pair.isSeq() || pair.size() != 2)
          throw core::Error(weights_path.string() + ": bone '" + b.name() +
                            "': a weight entry must be [vertex, weight]");
        const int v =
            index_node(pair[0], int(remap.size()), weights_path, "bone '" + b.name() + "'");
        if (!pair[1].isReal() && !pair[1].isInt())
          throw core::Error(weights_path.string() + ": bone '" + b.name() +
                            "': a weight must be a number");
        const double weight = double(pair[1]);
        if (!(weight >= 0 && weight <= 1))
          throw core::Error(weights_path.string() + ": bone '" + b.name() + "': weight " +
                            std::to_string(weight) + " is outside 0..1");
        if (remap[v] >= 0)
          w[remap[v]][link] += float(weight);
      }
    }
  } catch (const cv::Exception& e) {
    throw core::Error(weights_path.string() + ": unexpected structure: " + e.err);
  }
  body.weight_links.resize(n);
  body.weights.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    std::array<int, 17> order;
    for (int i = 0; i < 17; ++i)
      order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return w[v][a] > w[v][b]; });
    float sum = 0;
    for (int i = 0; i < BodyMesh::kMaxInfluences; ++i)
      sum += w[v][order[i]];
    if (sum <= 0) {
      // Unweighted vertex: bind it to the nearest link axis.
      int best = 0;
      double best_d = 1e30;
      const V3 p = body.rest_positions[v].cast<double>();
      for (int l = 0; l < out.skeleton.size(); ++l) {
        const auto& k = out.skeleton.links[l];
        const V3 a = k.axis_rest();
        const double t = std::clamp((p - k.joint_rest_m).dot(a), 0.0, k.length_m());
        const double d = (p - (k.joint_rest_m + t * a)).norm();
        if (d < best_d)
          best_d = d, best = l;
      }
      // One influence; the other three have weight 0 (and the same link).
      body.weight_links[v].fill(std::uint8_t(best));
      body.weights[v] = {1.0f, 0.0f, 0.0f, 0.0f};
      continue;
    }
    for (int i = 0; i < BodyMesh::kMaxInfluences; ++i) {
      body.weight_links[v][i] = std::uint8_t(order[i]);
      body.weights[v][i] = w[v][order[i]] / sum;
    }
  }

  // Normals: area-weighted face normals (faces are counter-clockwise seen from outside).
  std::vector<V3> normals(n, V3::Zero());
  for (const auto& t : body.triangles) {
    const V3 a = body.rest_positions[t[0]].cast<double>(),
             b = body.rest_positions[t[1]].cast<double>(),
             c = body.rest_positions[t[2]].cast<double>();
    const V3 f = (b - a).cross(c - a);
    for (int i : t)
      normals[i] += f;
  }
  body.rest_normals.resize(n);
  for (std::size_t v = 0; v < n; ++v)
    body.rest_normals[v] =
        (normals[v].norm() > 0 ? normals[v].normalized() : V3::UnitY()).cast<float>();
  dress_body(out.skeleton, body);
  return out;
}

}  // namespace ti::studio
