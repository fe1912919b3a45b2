// The BVH reader (io/bvh.h): the CMU files against an independent reader, synthetic files in
// other layouts, units, and broken input. The retargeting is tested in
// tests/studio/test_bvh_motion.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/bvh_files.h"
#include "common/error_of.h"
#include "core/error.h"
#include "io/bvh.h"

namespace ti::io {
namespace {

using Eigen::Vector3d;
using test::cmu_dir;
using test::cmu_inch_file;
using test::CmuCase;
using test::daz_file;
using test::kDazFrameTime;
using test::kTiny;
using test::read_text;
using test::replaced;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// An independent reader and forward kinematics for the CMU files: whitespace tokens, Eigen
// AngleAxis in the listed channel order.

struct RefJoint {
  std::string name;
  int parent = -1;
  Vector3d offset = Vector3d::Zero();
  std::vector<std::string> channels;
};

struct RefClip {
  std::vector<RefJoint> joints;
  int frames = 0;
  double frame_time = 0;
  std::vector<double> first_frame;
};

RefClip read_reference(const std::string& text) {
  std::istringstream in(text);
  RefClip clip;
  std::vector<int> stack;
  std::vector<bool> end_site_stack;
  bool pending_end_site = false;
  int pending_joint = -1;
  std::string tok;
  while (in >> tok) {
    if (tok == "ROOT" || tok == "JOINT") {
      RefJoint j;
      in >> j.name;
      for (int k = static_cast<int>(stack.size()) - 1; k >= 0; --k)
        if (!end_site_stack[k]) {
          j.parent = stack[k];
          break;
        }
      clip.joints.push_back(j);
      pending_joint = static_cast<int>(clip.joints.size()) - 1;
    } else if (tok == "End") {
      in >> tok;  // Site
      pending_end_site = true;
    } else if (tok == "{") {
      stack.push_back(pending_end_site ? -1 : pending_joint);
      end_site_stack.push_back(pending_end_site);
      pending_end_site = false;
    } else if (tok == "}") {
      stack.pop_back();
      end_site_stack.pop_back();
    } else if (tok == "OFFSET") {
      Vector3d v;
      in >> v.x() >> v.y() >> v.z();
      if (!end_site_stack.back())
        clip.joints[stack.back()].offset = v;
    } else if (tok == "CHANNELS") {
      int n = 0;
      in >> n;
      for (int i = 0; i < n; ++i) {
        in >> tok;
        clip.joints[stack.back()].channels.push_back(tok);
      }
    } else if (tok == "MOTION") {
      in >> tok >> clip.frames;             // Frames: N
      in >> tok >> tok >> clip.frame_time;  // Frame Time: T
      size_t n = 0;
      for (const RefJoint& j : clip.joints)
        n += j.channels.size();
      clip.first_frame.resize(n);
      for (double& v : clip.first_frame)
        in >> v;
      break;
    }
  }
  return clip;
}

std::vector<Vector3d> reference_positions(const RefClip& clip) {
  std::vector<Eigen::Affine3d> g(clip.joints.size());
  size_t c = 0;
  for (size_t i = 0; i < clip.joints.size(); ++i) {
    const RefJoint& j = clip.joints[i];
    Eigen::Affine3d local = Eigen::Affine3d::Identity();
    Vector3d t = j.offset;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (const std::string& ch : j.channels) {
      const double v = clip.first_frame[c++];
      const int axis = ch[0] - 'X';
      if (ch.find("position") != std::string::npos) {
        t[axis] += v;
      } else {
        r = r * Eigen::AngleAxisd(v * kPi / 180, Vector3d::Unit(axis)).toRotationMatrix();
      }
    }
    local.translate(t);
    local.rotate(r);
    g[i] = j.parent < 0 ? local : g[j.parent] * local;
  }
  std::vector<Vector3d> p;
  for (const auto& t : g)
    p.push_back(t.translation());
  return p;
}

// ---------------------------------------------------------------------------------------------
// CMU files (cgspeed conversion)

class CmuTest : public ::testing::TestWithParam<CmuCase> {};

TEST_P(CmuTest, ParsesLikeAnIndependentReader) {
  const std::filesystem::path path = cmu_dir() / GetParam().file;
  REQUIRE_CMU_FILE(path);
  const std::string text = read_text(path);
  const auto t0 = std::chrono::steady_clock::now();
  const BvhClip parsed = parse_bvh(text, GetParam().file);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::cout << GetParam().file << ": parsed in " << ms << " ms\n";
  EXPECT_LT(ms, 250);  // a few ms in an optimized build; generous for sanitizers

  const BvhClip clip = load_bvh(path);
  EXPECT_EQ(clip.values, parsed.values);
  EXPECT_EQ(clip.name, path.string());

  EXPECT_EQ(clip.frame_count, GetParam().frames);
  EXPECT_NEAR(clip.frame_time_s, 0.0083333, 1e-12);
  EXPECT_EQ(clip.joints.size(), 31u);
  EXPECT_EQ(clip.channel_count, 96);
  EXPECT_EQ(clip.values.size(), static_cast<size_t>(GetParam().frames) * 96);
  using C = BvhChannel;
  EXPECT_EQ(clip.joints[0].channels, (std::vector<C>{C::kXposition, C::kYposition, C::kZposition,
                                                     C::kZrotation, C::kYrotation, C::kXrotation}));
  const int knee = clip.find("LeftKnee");
  const int shoulder = clip.find("LeftShoulder");
  ASSERT_GE(knee, 0);
  ASSERT_GE(shoulder, 0);
  EXPECT_EQ(clip.joints[knee].channels,
            (std::vector<C>{C::kZrotation, C::kYrotation, C::kXrotation}));
  EXPECT_EQ(clip.joints[shoulder].channels,
            (std::vector<C>{C::kZrotation, C::kXrotation, C::kYrotation}));
  ASSERT_TRUE(clip.joints[clip.find("Head")].end_site.has_value());

  const RefClip ref = read_reference(text);
  ASSERT_EQ(ref.joints.size(), clip.joints.size());
  EXPECT_EQ(ref.frames, clip.frame_count);
  const std::vector<Vector3d> expected = reference_positions(ref);
  const std::vector<Eigen::Isometry3d> g = clip.global_transforms(0);
  for (size_t i = 0; i < ref.joints.size(); ++i) {
    ASSERT_EQ(clip.joints[i].name, ref.joints[i].name);
    EXPECT_EQ(clip.joints[i].parent, ref.joints[i].parent);
    const Vector3d d = g[i].translation() - expected[i];
    EXPECT_LE(d.norm(), 1e-9 * std::max(1.0, expected[i].norm())) << ref.joints[i].name;
  }
  for (const char* name : {"Head", "LeftWrist", "RightAnkle", "LeftKnee"}) {
    const int j = clip.find(name);
    ASSERT_GE(j, 0) << name;
    EXPECT_TRUE(g[j].translation().isApprox(expected[j], 1e-9)) << name;
  }
  EXPECT_EQ(detect_unit(clip), BvhUnit::kCmu);
}

INSTANTIATE_TEST_SUITE_P(Cmu, CmuTest, test::cmu_cases(), test::cmu_case_name);

// ---------------------------------------------------------------------------------------------
// A Daz-style file: centimetres, XYZ rotation order, T-pose, facing +z, tabs.

TEST(BvhDaz, ParsesCrlfTabsAndXyzOrder) {
  const std::string text = daz_file();
  ASSERT_NE(text.find("\r\n"), std::string::npos);
  const BvhClip clip = parse_bvh(text, "daz.bvh");
  EXPECT_EQ(clip.name, "daz.bvh");
  EXPECT_EQ(clip.joints.size(), 21u);
  EXPECT_EQ(clip.channel_count, 6 + 20 * 3);
  EXPECT_EQ(clip.frame_count, 6);
  EXPECT_DOUBLE_EQ(clip.frame_time_s, kDazFrameTime);
  const int shldr = clip.find("lShldr");
  ASSERT_GE(shldr, 0);
  using C = BvhChannel;
  EXPECT_EQ(clip.joints[shldr].channels,
            (std::vector<C>{C::kXrotation, C::kYrotation, C::kZrotation}));
  EXPECT_EQ(clip.joints[clip.find("lThigh")].parent, clip.find("lButtock"));
  EXPECT_EQ(detect_unit(clip), BvhUnit::kCentimetre);
  // Rest: hip at 100 cm, head end at 178 cm.
  const std::vector<Eigen::Isometry3d> rest = clip.rest_transforms();
  EXPECT_TRUE(rest[clip.find("head")].translation().isApprox(Vector3d(0, 158, 0)));
  // Frame 5: X 90 then Z 90 on lShldr; intrinsic order: the forearm points forward (+z).
  const std::vector<Eigen::Isometry3d> g = clip.global_transforms(5);
  const Vector3d arm = g[clip.find("lForeArm")].translation() - g[shldr].translation();
  EXPECT_TRUE(arm.isApprox(Vector3d(0, 0, 28), 1e-9)) << arm.transpose();
}

// ---------------------------------------------------------------------------------------------
// Parsing details and broken input
TEST(BvhParse, AcceptsLooseFormatting) {
  std::string text = kTiny;
  text = replaced(text, "Frame Time: 0.5", "Frame   Time:\t0.5   ");
  text = replaced(text, "ROOT Hips", "root   Hips   ");
  text = replaced(text, "OFFSET 0 10 0", "OFFSET\t0   +10\t0  ");
  text = replaced(text, "0 1 2 3 4 5 6 7 8\n0", "0 1 2 3 4 5 6 7 8   \n\n  +0");
  const BvhClip clip = parse_bvh(text, "loose.bvh");
  EXPECT_EQ(clip.joints.size(), 2u);
  EXPECT_EQ(clip.joints[0].name, "Hips");
  EXPECT_EQ(clip.joints[1].offset, Vector3d(0, 10, 0));
  ASSERT_TRUE(clip.joints[1].end_site);
  EXPECT_EQ(*clip.joints[1].end_site, Vector3d(0, 10, 0));
  EXPECT_EQ(clip.joints[1].first_channel, 6);
  EXPECT_EQ(clip.frame_count, 2);
  EXPECT_EQ(clip.values[9 + 8], 8);
  EXPECT_EQ(clip.find("Chest"), 1);
  EXPECT_EQ(clip.find("Nope"), -1);
  // Names with spaces (3ds max biped), CR-only line ends.
  std::string biped = replaced(kTiny, "JOINT Chest", "JOINT Bip01 Spine1");
  for (char& c : biped)
    if (c == '\n')
      c = '\r';
  const BvhClip b = parse_bvh(biped, "biped.bvh");
  EXPECT_EQ(b.joints[1].name, "Bip01 Spine1");
  // Tiny values underflow to zero; a file of one frame without a final newline.
  const BvhClip u =
      parse_bvh(replaced(replaced(kTiny, "Frames: 2", "Frames: 1"),
                         "0 1 2 3 4 5 6 7 8\n0 1 2 3 4 5 6 7 8\n", "1e-400 1 2 3 4 5 6 7 8"),
                "u.bvh");
  EXPECT_EQ(u.values[0], 0);
}

TEST(BvhParse, GlobalTransformsFollowTheChannels) {
  // Root at (0, 1, 2) rotated 90 degrees about z (channels Z then Y then X): Chest's offset
  // (0, 10, 0) turns to (-10, 0, 0).
  std::string text = kTiny;
  text = replaced(text, "0 1 2 3 4 5 6 7 8\n0 1 2 3 4 5 6 7 8\n",
                  "0 1 2 90 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n");
  const BvhClip clip = parse_bvh(text, "g.bvh");
  const std::vector<Eigen::Isometry3d> g = clip.global_transforms(0);
  EXPECT_TRUE(g[0].translation().isApprox(Vector3d(0, 1, 2)));
  EXPECT_TRUE(g[1].translation().isApprox(Vector3d(-10, 1, 2)));
  EXPECT_TRUE(clip.rest_transforms()[1].translation().isApprox(Vector3d(0, 10, 0)));
  EXPECT_THROW(clip.global_transforms(2), core::Error);
  EXPECT_THROW(clip.global_transforms(-1), core::Error);
}

TEST(BvhParse, Units) {
  EXPECT_EQ(metres_per_unit(BvhUnit::kCmu), 0.0254 / 0.45);
  EXPECT_EQ(metres_per_unit(BvhUnit::kFoot), 0.3048);
  EXPECT_THROW(metres_per_unit(BvhUnit::kAuto), core::Error);
  EXPECT_EQ(unit_name(BvhUnit::kCmu), "cmu");
  EXPECT_EQ(unit_name(BvhUnit::kInch), "inch");
  EXPECT_EQ(unit_name(BvhUnit::kAuto), "auto");
  // kTiny is 20 units tall: no plausible unit (cmu starts at 21.3).
  const BvhClip clip = parse_bvh(kTiny, "tiny.bvh");
  EXPECT_ERROR_HAS(detect_unit(clip), "20");
  EXPECT_ERROR_HAS(detect_unit(clip), "BvhOptions::unit");
  // 1.7 file units: metres; 5.5: feet; 30: cmu.
  for (const auto& [height, unit] :
       std::vector<std::pair<double, BvhUnit>>{{1.7, BvhUnit::kMetre},
                                               {5.5, BvhUnit::kFoot},
                                               {30, BvhUnit::kCmu},
                                               {65, BvhUnit::kInch},
                                               {170, BvhUnit::kCentimetre},
                                               {1700, BvhUnit::kMillimetre}}) {
    BvhClip c = clip;
    c.joints[1].offset = Vector3d(0, height / 2, 0);
    c.joints[1].end_site = Vector3d(0, height / 2, 0);
    EXPECT_EQ(detect_unit(c), unit) << height;
  }
}

TEST(BvhParse, BrokenInputNamesTheProblem) {
  const std::string daz = daz_file();
  const std::string inch = cmu_inch_file();
  auto parse = [](const std::string& text) { return parse_bvh(text, "bad.bvh"); };

  // Truncated in the hierarchy and in the motion.
  const std::string cut = daz.substr(0, daz.find("JOINT lShin"));
  EXPECT_ERROR_HAS(parse(cut), "ends inside joint 'lThigh'");
  EXPECT_ERROR_HAS(parse(cut), "bad.bvh:");
  EXPECT_ERROR_HAS(parse(daz.substr(0, daz.find("lShin"))), "the file ends after JOINT");
  const size_t motion = inch.find("MOTION");
  const size_t third = inch.find('\n', inch.find('\n', inch.find("Frame Time")) + 1) + 1;
  EXPECT_ERROR_HAS(parse(inch.substr(0, third)), "truncated: 1 frames found");
  EXPECT_ERROR_HAS(parse(inch.substr(0, third)), "declares 4");
  EXPECT_ERROR_HAS(parse(inch.substr(0, third + 20)), "truncated");
  EXPECT_ERROR_HAS(parse(inch.substr(0, third + 20)), "frame 1 has");
  EXPECT_ERROR_HAS(parse(inch.substr(0, motion)), "no MOTION");
  EXPECT_ERROR_HAS(parse(inch.substr(0, motion + 7)), "Frames:");
  EXPECT_ERROR_HAS(parse(""), "empty");
  EXPECT_ERROR_HAS(parse("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n"), "no ROOT");

  // A frame line with a missing value: the counts, and the line (line 1 is HIERARCHY).
  std::string tiny = kTiny;
  EXPECT_ERROR_HAS(parse(replaced(tiny, "0 1 2 3 4 5 6 7 8\n0", "0 1 2 3 4 5 6 7\n0")),
                   "bad.bvh:19: frame 0 has 8 values, the hierarchy declares 9 channels");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "0 1 2 3 4 5 6 7 8\n0", "0 1 2 3 4 5 6 7 8 9\n0")),
                   "frame 0 has 10 values");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "5 6 7 8\n0", "5 x 7 8\n0")), "'x' is not a number");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "5 6 7 8\n0", "5 1e400 7 8\n0")), "out of range");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "5 6 7 8\n0", "5 nan 7 8\n0")), "not finite");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "5 6 7 8\n0", "5 inf 7 8\n0")), "not finite");
  EXPECT_ERROR_HAS(parse(tiny + "1 2 3 4 5 6 7 8 9\n"), "more frame lines");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frames: 2", "Frames: two")), "Frames: 'two'");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frames: 2", "Frames: 2.5")), "not a whole number");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frames: 2", "Frames: -1")), "negative");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frames: 2", "Frames: 99999999999999")), "too large");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frame Time: 0.5", "Frame Time: 0")), "positive");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frame Time: 0.5", "Frame Time: -1")), "positive");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Frame Time: 0.5", "Frame Rate: 2")), "Frame Time");

  // Hierarchy problems.
  EXPECT_ERROR_HAS(parse(replaced(tiny, "Zrotation Yrotation Xrotation\n    End",
                                  "Zrotation Wrotation Xrotation\n    End")),
                   "unknown channel 'Wrotation'");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation")),
                   "declares 4 channels but lists 3");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "CHANNELS 3", "CHANNELS three")), "'three'");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "JOINT Chest", "JOINT Hips")), "'Hips' repeats");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "OFFSET 0 10 0", "OFFSET 0 10")), "has 2 values");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "OFFSET 0 10 0", "OFFSET 0 x 0")), "'x' is not a number");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "}\nMOTION", "}\n}\nMOTION")), "unbalanced");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "  }\n}\nMOTION", "  }\nMOTION")), "MOTION inside");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "HIERARCHY", "HIERARCHIE")), "expected HIERARCHY");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "ROOT Hips", "ROOT")), "without a name");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "    End Site", "    Foo")), "unexpected 'Foo'");
  EXPECT_ERROR_HAS(parse(replaced(tiny, "}\nMOTION", "}\nROOT B\n{\n}\nMOTION")), "second ROOT");

  EXPECT_ERROR_HAS(load_bvh("/nonexistent/walk.bvh"), "/nonexistent/walk.bvh");
}

TEST(BvhParse, NeverCrashesOnDamagedInput) {
  const std::string text = kTiny;
  const std::string inch = cmu_inch_file();
  int errors = 0;
  for (const std::string& base : {text, inch}) {
    for (size_t n = 0; n <= base.size(); ++n) {
      try {
        parse_bvh(base.substr(0, n), "cut.bvh");
      } catch (const core::Error&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 100);
  // Deterministic byte damage.
  ti::test::for_each_damaged(inch, 3000, [](const std::string& s) {
    try {
      const BvhClip clip = parse_bvh(s, "damaged.bvh");
      EXPECT_EQ(clip.values.size(),
                static_cast<size_t>(clip.frame_count) * static_cast<size_t>(clip.channel_count));
    } catch (const core::Error&) {
    }
  });
}

}  // namespace
}  // namespace ti::io
