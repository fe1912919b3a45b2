// The JSON skeleton and pose files (io/skeleton_file.h).
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "core/error.h"
#include "io/skeleton_file.h"
#include "studio/performer_skeleton.h"

namespace {

using ti::io::parse_pose_json;
using ti::io::parse_skeleton_json;

TEST(SkeletonFile, TheStudioSkeletonRoundTripsExactly) {
  const ti::core::Skeleton s = ti::studio::performer_skeleton();
  const std::string text = ti::io::write_skeleton_json(s);
  EXPECT_NE(text.find("\"skeleton_version\": 1"), std::string::npos) << text.substr(0, 200);
  EXPECT_EQ(parse_skeleton_json(text, "studio.json"), s);
}

TEST(SkeletonFile, APoseRoundTrips) {
  const ti::core::Skeleton s = ti::studio::performer_skeleton();
  ti::core::Pose pose = ti::core::Pose::rest(s);
  std::mt19937 rng(4);
  std::normal_distribution<double> n;
  for (auto& q : pose.local_rotations)
    q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  pose.root_position_m = {0.1, 0.95, -0.2};
  const ti::core::Pose back = parse_pose_json(ti::io::write_pose_json(s, pose), "pose.json", s);
  EXPECT_EQ(back.root_position_m, pose.root_position_m);
  ASSERT_EQ(back.local_rotations.size(), pose.local_rotations.size());
  for (std::size_t i = 0; i < pose.local_rotations.size(); ++i)
    EXPECT_LT((back.local_rotations[i].coeffs() - pose.local_rotations[i].coeffs()).norm(), 1e-15);
}

// Every skeleton a file gives has a pose file: its link names are keys the writer can write.
TEST(SkeletonFile, EveryLinkNameAllowedHasAPoseFile) {
  ti::core::Skeleton s;
  s.links = {ti::core::make_link("_Bip01 L-Thigh 2", -1, {0, 1, 0}, {0, 0.5, 0}, 0.1),
             ti::core::make_link(std::string(64, 'z'), 0, {0, 0.5, 0}, {0, 0, 0}, 0.1)};
  const ti::core::Skeleton back = parse_skeleton_json(ti::io::write_skeleton_json(s), "s.json");
  ASSERT_EQ(back, s);
  ti::core::Pose pose = ti::core::Pose::rest(s);
  pose.local_rotations[1] = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()));
  const ti::core::Pose again = parse_pose_json(ti::io::write_pose_json(back, pose), "p.json", back);
  EXPECT_TRUE(again.local_rotations[1].isApprox(pose.local_rotations[1], 1e-15));
}

TEST(SkeletonFile, AHandWrittenFile) {
  const std::string text = R"({
    "skeleton_version": 1,
    "links": [
      {"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 1.2, 0], "radius": 0.15},
      {"name": "chest", "parent": "pelvis", "joint": [0, 1.2, 0], "tip": [0, 1.5, 0],
       "radius": 0.16},
      {"name": "thigh_l", "parent": "pelvis", "joint": [0.1, 1, 0], "tip": [0.1, 0.55, 0],
       "radius": 0.08}
    ]
  })";
  const ti::core::Skeleton s = parse_skeleton_json(text, "hand.json");
  ASSERT_EQ(s.size(), 3);
  EXPECT_EQ(s.links[2].parent, 0);
  EXPECT_DOUBLE_EQ(s.links[2].length_m(), 0.45);
  // A pose naming one link; the others keep the rest rotation.
  const ti::core::Pose p = parse_pose_json(
      R"({"pose_version": 1, "root_position": [0, 1, 0.5],
          "rotations": {"chest": [0.7071067811865476, 0.7071067811865476, 0, 0]}})",
      "p.json", s);
  EXPECT_EQ(p.root_position_m, Eigen::Vector3d(0, 1, 0.5));
  EXPECT_TRUE(p.local_rotations[0].isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_NEAR(p.local_rotations[1].angularDistance(Eigen::Quaterniond::Identity()), M_PI / 2,
              1e-12);
}

TEST(SkeletonFile, BrokenFilesNameTheFieldAtFault) {
  const std::string pelvis =
      R"({"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 1.2, 0], "radius": 0.15})";
  auto skeleton_error = [](const std::string& links, const std::string& extra = "") {
    try {
      parse_skeleton_json(R"({"skeleton_version": 1, )" + extra + R"("links": [)" + links + "]}",
                          "a.json");
    } catch (const ti::core::Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {skeleton_error(pelvis + R"(, {"name": "leg", "parent": "hip", "joint": [0, 1, 0],
                       "tip": [0, 0.5, 0], "radius": 0.1})"),
       "a.json: links[1].parent: 'hip' is not an earlier link"},
      {skeleton_error(pelvis + R"(, {"name": "pelvis", "parent": "pelvis", "joint": [0, 1, 0],
                       "tip": [0, 0.5, 0], "radius": 0.1})"),
       "a.json: links[1].name: 'pelvis' names an earlier link too"},
      {skeleton_error(pelvis + R"(, {"name": "leg", "joint": [0, 1, 0], "tip": [0, 0.5, 0],
                       "radius": 0.1})"),
       "a.json: links[1].parent: missing: only the first link is the root"},
      {skeleton_error(R"({"name": "pelvis", "joint": [0, 1], "tip": [0, 1.2, 0], "radius": 1})"),
       "a.json: links[0].joint: expected 3 numbers"},
      {skeleton_error(R"({"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 1, 0], "radius": 1})"),
       "a.json: links[0].tip: the tip is at the joint"},
      {skeleton_error(R"({"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 0})"),
       "a.json: links[0].radius: must be positive"},
      {skeleton_error(R"({"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1,
                          "colour": 3})"),
       "a.json: links[0].colour: unknown field"},
      {skeleton_error(""), "a.json: links: expected a non-empty sequence"},
      {skeleton_error(pelvis, R"("units": "m", )"), "a.json: units: unknown field"},
      // A pose file names links as keys, which OpenCV's writer allows only of these characters.
      {skeleton_error(R"({"name": "hips:1", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1})"),
       "a.json: links[0].name: 'hips:1' has a character other than letters, digits, '_', '-' "
       "and ' '"},
      {skeleton_error(R"({"name": "1st", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1})"),
       "a.json: links[0].name: '1st' does not start with a letter or '_'"},
      {skeleton_error(std::string(R"({"name": ")") + "\xc3\xa9" +
                      R"(", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1})"),
       "does not start with a letter or '_'"},
      {skeleton_error(R"({"name": ")" + std::string(65, 'a') +
                      R"(", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1})"),
       "a.json: links[0].name: '" + std::string(65, 'a') + "' 65 bytes, more than 64"},
      {skeleton_error(R"({"name": "", "joint": [0, 1, 0], "tip": [0, 2, 0], "radius": 1})"),
       "a.json: links[0].name: '' empty"},
  };
  for (const auto& [got, want] : cases)
    EXPECT_NE(got.find(want), std::string::npos) << got << "\n  wanted: " << want;
  EXPECT_THROW(parse_skeleton_json(R"({"skeleton_version": 2, "links": [)" + pelvis + "]}", "v"),
               ti::core::Error);
  EXPECT_THROW(parse_skeleton_json("not json at all {", "garbage"), ti::core::Error);
  EXPECT_THROW(parse_skeleton_json("[1, 2]", "array"), ti::core::Error);

  const ti::core::Skeleton s =
      parse_skeleton_json(R"({"skeleton_version": 1, "links": [)" + pelvis + "]}", "ok.json");
  auto pose_error = [&](const std::string& text) {
    try {
      parse_pose_json(text, "p.json", s);
    } catch (const ti::core::Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(pose_error(R"({"pose_version": 1, "root_position": [0, 1, 0],
                          "rotations": {"neck": [1, 0, 0, 0]}})")
                .find("p.json: rotations.neck: the skeleton has no link 'neck'"),
            std::string::npos);
  EXPECT_NE(pose_error(R"({"pose_version": 1, "root_position": [0, 1, 0],
                          "rotations": {"pelvis": [2, 0, 0, 0]}})")
                .find("p.json: rotations.pelvis: not a unit quaternion"),
            std::string::npos);
  EXPECT_NE(
      pose_error(R"({"pose_version": 1, "rotations": {}})").find("p.json: root_position: missing"),
      std::string::npos);
}

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i)
    out += s;
  return out;
}

std::string skeleton_error(const std::string& text) {
  try {
    parse_skeleton_json(text, "a.json");
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "(no error)";
}

const char* const kPelvis =
    R"({"name": "pelvis", "joint": [0, 1, 0], "tip": [0, 1.2, 0], "radius": 0.15})";

TEST(SkeletonFile, DeepNestingIsAnErrorNotACrash) {
  // About 140 kB: deep enough to overflow the stack of OpenCV's recursive parser.
  const std::string deep = repeat("[", 70000) + repeat("]", 70000);
  EXPECT_EQ(skeleton_error(R"({"skeleton_version": )" + deep + "}"),
            "a.json: line 1: nested 70001 levels deep (the limit is 64)");
  const ti::core::Skeleton s = parse_skeleton_json(
      R"({"skeleton_version": 1, "links": [)" + std::string(kPelvis) + "]}", "ok.json");
  try {
    parse_pose_json(R"({"pose_version": 1, "root_position": )" + deep + "}", "p.json", s);
    FAIL() << "accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_STREQ(e.what(), "p.json: line 1: nested 70001 levels deep (the limit is 64)");
  }
  // 64 levels are read, and fail for what they are.
  EXPECT_EQ(skeleton_error(R"({"skeleton_version": )" + repeat("[", 63) + repeat("]", 63) + "}"),
            "a.json: skeleton_version: expected an integer, found a sequence");
  EXPECT_EQ(skeleton_error(R"({"skeleton_version": )" + repeat("[", 64) + repeat("]", 64) + "}"),
            "a.json: line 1: nested 65 levels deep (the limit is 64)");
  // Brackets in strings do not count: the name is read (and refused for what it is).
  const std::string name = repeat("[{", 100);
  EXPECT_EQ(skeleton_error(R"({"skeleton_version": 1, "links": [{"name": ")" + name +
                           R"(", "joint": [0, 1, 0], "tip": [0, 1.2, 0], "radius": 0.15}]})"),
            "a.json: links[0].name: '" + name +
                "' 200 bytes, more than 64 (a link's name is a key of the pose file)");
}

// OpenCV reads a text with a YAML directive as YAML whatever format it was asked for, and its
// YAML parser throws std::length_error for a key without a name after an indented one.
TEST(SkeletonFile, AYamlKeyWithoutANameIsAnErrorNotAnEscapedException) {
  const std::string text = "%YAML:1.0\n---\na:\n    -\n        r: 4\n        : 64\n";
  EXPECT_EQ(skeleton_error(text).rfind("a.json: not valid JSON (", 0), 0u) << skeleton_error(text);
  const ti::core::Skeleton s = parse_skeleton_json(
      R"({"skeleton_version": 1, "links": [)" + std::string(kPelvis) + "]}", "ok.json");
  try {
    parse_pose_json(text, "p.json", s);
    FAIL() << "accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("p.json: not valid JSON (", 0), 0u) << e.what();
  }
}

TEST(SkeletonFile, TheVersionDoesNotWrapAt32Bits) {
  auto version_error = [](const std::string& version) {
    return skeleton_error(R"({"skeleton_version": )" + version + R"(, "links": [)" +
                          std::string(kPelvis) + "]}");
  };
  EXPECT_EQ(version_error("1"), "(no error)");
  // 4294967297 would wrap to 1, 2147483648 to -2147483648, -2147483649 to 2147483647.
  for (const char* v : {"2147483647", "2147483648", "-2147483648", "-2147483649", "4294967297"})
    EXPECT_EQ(version_error(v),
              "a.json: skeleton_version: " + std::string(v) + " is out of range [0, 1048576]");
  EXPECT_EQ(version_error("1e10"), "a.json: skeleton_version: 1e+10 is out of range [0, 1048576]");
  EXPECT_EQ(version_error("1.5"),
            "a.json: skeleton_version: expected an integer, found a number (1.5)");
  EXPECT_EQ(version_error("2"),
            "a.json: skeleton_version: unsupported version 2 (this build reads 1)");
}

}  // namespace
