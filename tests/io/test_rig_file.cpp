// The rig file (io/rig_file.h): exact round trips, and broken files refused naming the field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/rig.h"
#include "io/rig_file.h"

using ti::core::CameraRole;
using ti::core::Rig;

namespace {

Rig two_cluster_rig() {
  Rig rig;
  for (int id : {3, 7}) {
    ti::core::Cluster cl;
    cl.id = id;
    for (CameraRole role : ti::core::kCameraRoles) {
      ti::core::Camera& c = cl.camera(role);
      c.width = 320;
      c.height = 240;
      c.intrinsics = {255.123456789012345 + id, 256.1 + static_cast<int>(role), 160.25, 119.875};
      c.distortion = {-0.1 / 3.0, 0.01, 1e-4, -2e-4, 1.0 / 7.0};
      c.extrinsics.rotation = Eigen::AngleAxisd(0.1 * id + 0.01 * static_cast<int>(role),
                                                Eigen::Vector3d(0.3, 1, 0.2).normalized())
                                  .toRotationMatrix();
      c.extrinsics.translation_m = {std::cos(id) * 2.0, 1.6,
                                    std::sin(id) * 2.0 + 0.1 * static_cast<int>(role)};
    }
    rig.clusters.push_back(cl);
  }
  rig.clusters[0].guids[0] = "00b09d0100a1b2c3";
  rig.clusters[0].guids[3] = "0123456789";  // digits only: must stay a string
  rig.clusters[1].trigger = ti::core::Trigger{0, 3};
  return rig;
}

// Replaces the first occurrence of `from` after `after` in `text`.
std::string replace_once(std::string text, const std::string& from, const std::string& to,
                         const std::string& after = "") {
  const std::size_t start = after.empty() ? 0 : text.find(after);
  EXPECT_NE(start, std::string::npos) << after;
  const std::size_t pos = text.find(from, start);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos)
    text.replace(pos, from.size(), to);
  return text;
}

std::string error_of(const std::string& yaml) {
  try {
    ti::io::parse_rig(yaml, "bad.yaml");
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(Rig, RoundTripsExactlyThroughAFile) {
  const Rig rig = two_cluster_rig();
  const auto path = std::filesystem::temp_directory_path() / "ti_test_rig.yaml";
  ti::io::save_rig(rig, path);
  const Rig back = ti::io::load_rig(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.clusters.size(), 2u);
  EXPECT_EQ(back, rig);  // bit-exact doubles, GUIDs and trigger settings
  EXPECT_EQ(back.find(7)->trigger->source, 3);
  EXPECT_EQ(back.find(3)->guids[3], "0123456789");
  EXPECT_EQ(back.find(5), nullptr);
}

TEST(Rig, TheWorkspaceRoundTripsAndIsChecked) {
  Rig rig = two_cluster_rig();
  EXPECT_EQ(ti::io::rig_to_yaml(rig).find("workspace"), std::string::npos);  // optional
  rig.workspace = ti::core::Workspace{{-1, 0, -1.5}, {1, 2.5, 1.25}};
  const std::string yaml = ti::io::rig_to_yaml(rig);
  EXPECT_EQ(ti::io::parse_rig(yaml, "rig.yaml"), rig);
  EXPECT_EQ(error_of(replace_once(yaml, "max: [ 1., 2.5", "max: [ -2., 2.5", "workspace")),
            "bad.yaml: workspace: min must be below max on every axis");
  EXPECT_EQ(error_of(replace_once(yaml, "max:", "maximum:", "workspace")),
            "bad.yaml: workspace.maximum: unknown field");
}

TEST(Rig, TextNamesRolesAndFields) {
  const std::string yaml = ti::io::rig_to_yaml(two_cluster_rig());
  for (const char* key : {"rig_version", "clusters", "role: reference", "role: colour",
                          "fx:", "distortion:", "rotation:", "translation:", "trigger:"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
}

TEST(Rig, MissingFieldIsNamed) {
  std::string yaml = ti::io::rig_to_yaml(two_cluster_rig());
  // Drop the fy line of the first cluster's second camera.
  const std::size_t cam = yaml.find("role: second");
  const std::size_t line = yaml.rfind('\n', yaml.find("fy:", cam)) + 1;
  yaml.erase(line, yaml.find('\n', line) - line + 1);
  EXPECT_EQ(error_of(yaml), "bad.yaml: clusters[0].cameras[1].fy: missing");
}

TEST(Rig, WrongTypeIsNamed) {
  const std::string yaml =
      replace_once(ti::io::rig_to_yaml(two_cluster_rig()), "width: 320", "width: wide", "id: 7");
  EXPECT_EQ(error_of(yaml),
            "bad.yaml: clusters[1].cameras[0].width: expected an integer, found a string");
}

TEST(Rig, WrongSizeIsNamed) {
  std::string yaml = ti::io::rig_to_yaml(two_cluster_rig());
  const std::size_t d = yaml.find("translation: [", yaml.find("role: third"));
  const std::size_t comma = yaml.find(',', d);
  yaml.erase(comma, yaml.find(',', comma + 1) - comma);  // drop one number
  EXPECT_EQ(
      error_of(yaml),
      "bad.yaml: clusters[0].cameras[2].translation: expected 3 numbers (x y z metres), found 2");
}

TEST(Rig, NonRotationIsRefused) {
  Rig rig = two_cluster_rig();
  std::string yaml = ti::io::rig_to_yaml(rig);
  // Shift the elements of cluster 7's colour camera rotation by one place: no longer a rotation.
  const std::size_t r = yaml.find("rotation: [", yaml.find("role: colour", yaml.find("id: 7")));
  yaml.insert(yaml.find('[', r) + 1, "2.0e+00, ");
  const std::size_t end = yaml.find(']', r);
  yaml.erase(yaml.rfind(',', end), end - yaml.rfind(',', end));
  const std::string err = error_of(yaml);
  EXPECT_EQ(err.rfind("bad.yaml: clusters[1].cameras[3].rotation: not a rotation", 0), 0u) << err;

  Eigen::Matrix3d reflect = Eigen::Matrix3d::Identity();
  reflect(2, 2) = -1;
  rig.clusters[0].camera(CameraRole::kThird).extrinsics.rotation = reflect;
  EXPECT_THROW(ti::io::rig_to_yaml(rig), ti::core::Error);
}

TEST(Rig, DuplicateClusterIdIsRefused) {
  const std::string yaml = replace_once(ti::io::rig_to_yaml(two_cluster_rig()), "id: 7", "id: 3");
  EXPECT_EQ(error_of(yaml), "bad.yaml: clusters[1].id: duplicate cluster id 3");
}

TEST(Rig, DuplicateOrUnknownRoleIsRefused) {
  const std::string dup =
      replace_once(ti::io::rig_to_yaml(two_cluster_rig()), "role: third", "role: second");
  EXPECT_EQ(error_of(dup), "bad.yaml: clusters[0].cameras[2].role: duplicate role 'second'");
  const std::string unknown =
      replace_once(ti::io::rig_to_yaml(two_cluster_rig()), "role: third", "role: fourth");
  EXPECT_NE(error_of(unknown).find("clusters[0].cameras[2].role: unknown role 'fourth'"),
            std::string::npos);
}

TEST(Rig, BrokenFilesAreRefusedWithTheirName) {
  EXPECT_NE(error_of("rig_version: 1\nclusters: [ {id: 0, cameras: [ }\n").find("bad.yaml: "),
            std::string::npos);
  EXPECT_EQ(error_of("rig_version: 1\n"), "bad.yaml: clusters: missing");
  EXPECT_EQ(error_of("rig_version: 2\nclusters: []\n"),
            "bad.yaml: rig_version: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(error_of("rig_version: 1\nclusters: []\n"),
            "bad.yaml: clusters: the rig has no cluster");
  try {
    ti::io::load_rig("/nonexistent/rig.yaml");
    FAIL() << "loaded a missing file";
  } catch (const ti::core::Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/rig.yaml: cannot open the rig file");
  }
}

TEST(Rig, SaveDoesNotClobberOnInvalidRig) {
  const auto path = std::filesystem::temp_directory_path() / "ti_test_rig_keep.yaml";
  ti::io::save_rig(two_cluster_rig(), path);
  Rig bad = two_cluster_rig();
  bad.clusters[1].id = 3;
  EXPECT_THROW(ti::io::save_rig(bad, path), ti::core::Error);
  EXPECT_EQ(ti::io::load_rig(path), two_cluster_rig());
  std::filesystem::remove(path);
}

TEST(Rig, UnknownAndRepeatedFieldsAreRefused) {
  const std::string yaml = ti::io::rig_to_yaml(two_cluster_rig());
  EXPECT_EQ(error_of(replace_once(yaml, "trigger:", "triger:")),
            "bad.yaml: clusters[1].triger: unknown field");
  EXPECT_EQ(error_of(replace_once(yaml, "role: colour", "role: colour\n            fxx: 1.")),
            "bad.yaml: clusters[0].cameras[3].fxx: unknown field");
  EXPECT_EQ(error_of(replace_once(yaml, "id: 7", "id: 7\n      id: 8")),
            "bad.yaml: clusters[1].id: given twice");
  EXPECT_EQ(error_of("rig_version: 1\nclusters: []\nextra: 1\n"), "bad.yaml: extra: unknown field");
}

TEST(Rig, IntegersBeyond32BitsAreRefusedNotWrapped) {
  const std::string yaml = ti::io::rig_to_yaml(two_cluster_rig());
  auto width = [&](const std::string& value) {
    return error_of(replace_once(yaml, "width: 320", "width: " + value));
  };
  // 4294967616 would wrap to 320, 2147483648 to -2147483648, -2147483649 to 2147483647.
  for (const char* value : {"2147483647", "2147483648", "-2147483648", "-2147483649", "4294967297",
                            "4294967616", "-4294967295"})
    EXPECT_EQ(width(value), "bad.yaml: clusters[0].cameras[0].width: " + std::string(value) +
                                " is out of range [1, 65535]");
  EXPECT_EQ(width("1e10"),
            "bad.yaml: clusters[0].cameras[0].width: 1e+10 is out of range [1, 65535]");
  EXPECT_EQ(width("1.5"),
            "bad.yaml: clusters[0].cameras[0].width: expected an integer, found a number (1.5)");
  EXPECT_EQ(width("65536"),
            "bad.yaml: clusters[0].cameras[0].width: 65536 is out of range [1, 65535]");
  EXPECT_EQ(
      error_of(
          "rig_version: 1\nclusters:\n  - { id: 0, trigger: { mode: 0, source: 4294967296 } }\n"),
      "bad.yaml: clusters[0].trigger.source: 4294967296 is out of range [0, 3]");
  EXPECT_EQ(error_of("rig_version: 4294967297\nclusters: []\n"),
            "bad.yaml: rig_version: 4294967297 is out of range [0, 1048576]");
  EXPECT_EQ(error_of("# width: 99999999999 in a comment is fine\nrig_version: 1\nclusters: []\n"),
            "bad.yaml: clusters: the rig has no cluster");
  // A number field reads such an integer as the number it is, not wrapped to 1.
  const Rig rig = ti::io::parse_rig(replace_once(yaml, "fx: ", "fx: 4294967297 #"), "big.yaml");
  EXPECT_EQ(rig.clusters[0].cameras[0].intrinsics.fx, 4294967297.0);
}

TEST(Rig, DeepNestingIsAnErrorNotACrash) {
  auto repeat = [](const std::string& s, int n) {
    std::string out;
    for (int i = 0; i < n; ++i)
      out += s;
    return out;
  };
  // About 140 kB each: deep enough to overflow the stack of OpenCV's recursive parser.
  EXPECT_EQ(error_of("rig_version: " + repeat("[", 70000) + repeat("]", 70000) + "\n"),
            "bad.yaml: line 1: nested 70001 levels deep (the limit is 64)");
  EXPECT_EQ(error_of("rig_version: 1\nclusters:\n  " + repeat("- ", 70000) + "1\n"),
            "bad.yaml: line 3: nested 70001 levels deep (the limit is 64)");
  EXPECT_EQ(error_of(R"({"rig_version": )" + repeat("[", 70000) + repeat("]", 70000) + "}"),
            "bad.yaml: line 1: nested 70001 levels deep (the limit is 64)");
  // 64 levels are read, and fail for what they are.
  EXPECT_EQ(error_of("rig_version: " + repeat("[", 63) + repeat("]", 63) + "\n"),
            "bad.yaml: rig_version: expected an integer, found a sequence");
  EXPECT_EQ(error_of("rig_version: " + repeat("[", 64) + repeat("]", 64) + "\n"),
            "bad.yaml: line 1: nested 65 levels deep (the limit is 64)");
  // Brackets in comments and strings do not count.
  Rig rig = two_cluster_rig();
  rig.clusters[1].guids[2] = "g" + repeat("[{", 100);
  const std::string yaml = "# " + repeat("[", 100) + "\n" + ti::io::rig_to_yaml(rig);
  EXPECT_EQ(ti::io::parse_rig(yaml, "brackets.yaml"), rig);
}

TEST(Rig, TextAfterTheEndOfTheDocumentIsAnErrorNotAHang) {
  // OpenCV would read a second document after "...", and loop for ever on its '-'.
  EXPECT_EQ(error_of("rig_version: 1\nclusters: []\n...\n- 1\n"),
            "bad.yaml: line 4: text after the end of the document");
  EXPECT_EQ(error_of("  rig_version: 1\n  clusters: []\n- 1\n"),
            "bad.yaml: line 3: text after the end of the document");
  EXPECT_EQ(error_of("rig_version: 1\nclusters: []\n...\n# the end\n"),
            "bad.yaml: clusters: the rig has no cluster");
}

TEST(Rig, TopLevelThatIsNotAMapIsAnError) {
  EXPECT_EQ(error_of("- 1\n- 2\n"),
            "bad.yaml: the rig file must be a map of rig_version and clusters");
}

// Found by fuzz_documents: OpenCV's parser threw std::length_error here, which left parse_rig.
TEST(Rig, AKeyWithoutANameIsAnErrorNotAnEscapedException) {
  EXPECT_EQ(error_of("    r:4\n    :::").rfind("bad.yaml: not a valid YAML rig file (", 0), 0u);
}

TEST(Rig, WhatSaveAcceptsLoadAccepts) {
  auto save_error = [](const Rig& rig) {
    try {
      ti::io::rig_to_yaml(rig);
    } catch (const ti::core::Error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  Rig rig = two_cluster_rig();
  rig.clusters[0].camera(CameraRole::kSecond).distortion.k2 = NAN;
  EXPECT_EQ(save_error(rig), "rig: clusters[0].cameras[1].distortion[1]: not a finite number");
  rig = two_cluster_rig();
  rig.clusters[1].camera(CameraRole::kReference).width = 100000;
  EXPECT_EQ(save_error(rig),
            "rig: clusters[1].cameras[0].width: 100000 is out of range [1, 65535]");
  rig = two_cluster_rig();
  rig.clusters[1].trigger->mode = 42;
  EXPECT_EQ(save_error(rig), "rig: clusters[1].trigger.mode: 42 is out of range [0, 15]");
  rig = two_cluster_rig();
  rig.clusters[0].camera(CameraRole::kColour).intrinsics.fx = INFINITY;
  EXPECT_EQ(save_error(rig), "rig: clusters[0].cameras[3].fx: not a finite number");
}

TEST(Rig, ADirectoryIsNotARigFile) {
  try {
    ti::io::load_rig(std::filesystem::temp_directory_path());
    FAIL() << "loaded a directory";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(": not a regular file"), std::string::npos) << e.what();
  }
}
