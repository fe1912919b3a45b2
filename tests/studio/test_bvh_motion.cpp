// The retargeting of BVH clips onto the performer (studio/bvh_motion.h): naming schemes, units,
// T-pose frames, interpolation, the feet on the floor, facing. The reader itself is tested in
// tests/io/test_bvh.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "common/bvh_files.h"
#include "common/error_of.h"
#include "core/error.h"
#include "io/bvh.h"
#include "studio/bvh_motion.h"
#include "studio/performer_skeleton.h"

namespace ti::studio {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using io::BvhClip;
using io::BvhUnit;
using io::detect_unit;
using io::load_bvh;
using io::parse_bvh;
using test::cmu_dir;
using test::cmu_inch_file;
using test::CmuCase;
using test::daz_file;
using test::Frame;
using test::kCmuFrameTime;
using test::kDazFrameTime;
using test::kTiny;
using test::replaced;
using test::with_motion;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Helpers

std::vector<Vector3d> joints_at(const BvhMotion& motion, const core::Skeleton& s, double t) {
  return core::joint_positions(s, core::forward_kinematics(s, motion.pose_at(t)));
}

// The lowest joint or link tip of the posed target.
double lowest_point(const BvhMotion& motion, const core::Skeleton& s, double t) {
  const std::vector<Eigen::Isometry3d> tr = core::forward_kinematics(s, motion.pose_at(t));
  double low = 1e9;
  for (int l = 0; l < s.size(); ++l)
    low =
        std::min({low, (tr[l] * s.links[l].joint_rest_m).y(), (tr[l] * s.links[l].tip_rest_m).y()});
  return low;
}

// The performer's lowest rest point: its toe tips.
constexpr double kRestLow = 0.035;

double angle_deg(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / kPi;
}

// ---------------------------------------------------------------------------------------------
// CMU files (cgspeed conversion)

class CmuTest : public ::testing::TestWithParam<CmuCase> {};

TEST_P(CmuTest, RetargetsOntoThePerformer) {
  const std::filesystem::path path = cmu_dir() / GetParam().file;
  REQUIRE_CMU_FILE(path);
  const core::Skeleton s = performer_skeleton();
  const BvhMotion motion(load_bvh(path), s);
  EXPECT_EQ(motion.scheme(), "cmu-cgspeed");
  EXPECT_EQ(motion.unit(), BvhUnit::kCmu);
  const BvhClip& clip = motion.clip();
  const std::vector<int>& m = motion.mapping();
  ASSERT_EQ(m.size(), static_cast<size_t>(s.size()));
  const std::map<std::string, std::string> expected = {{"pelvis", "Hips"},
                                                       {"thigh_l", "LeftHip"},
                                                       {"thigh_r", "RightHip"},
                                                       {"shin_l", "LeftKnee"},
                                                       {"shin_r", "RightKnee"},
                                                       {"foot_l", "LeftAnkle"},
                                                       {"upper_arm_l", "LeftShoulder"},
                                                       {"upper_arm_r", "RightShoulder"},
                                                       {"forearm_l", "LeftElbow"},
                                                       {"forearm_r", "RightElbow"},
                                                       {"hand_l", "LeftWrist"},
                                                       {"head", "Head"},
                                                       {"spine", "lowerback"},
                                                       {"chest", "Chest"}};
  for (const auto& [link, joint] : expected) {
    const int l = s.find(link);
    ASSERT_GE(l, 0);
    ASSERT_GE(m[l], 0) << link;
    EXPECT_EQ(clip.joints[m[l]].name, joint) << link;
  }
  EXPECT_FALSE(motion.skipped_t_pose());
  ASSERT_TRUE(motion.duration_s().has_value());
  EXPECT_NEAR(*motion.duration_s(), (GetParam().frames - 1) * 0.0083333, 1e-9);

  const core::Pose p0 = motion.pose_at(0);
  ASSERT_EQ(p0.local_rotations.size(), static_cast<size_t>(s.size()));
  EXPECT_TRUE(p0.root_position_m.allFinite());
  for (const Quaterniond& q : p0.local_rotations) {
    EXPECT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1, 1e-9);
  }
  const std::vector<Vector3d> j0 = joints_at(motion, s, 0);
  const double foot = std::min(j0[s.find("foot_l")].y(), j0[s.find("foot_r")].y());
  EXPECT_NEAR(foot, 0.08, 0.05);
  EXPECT_GT(j0[s.find("head")].y(), 1.4);
  // Upright, and the left side on the left: facing roughly +z.
  EXPECT_GT(j0[s.find("head")].y() - j0[0].y(), 0.4);

  // The clip is start, walk, stop: the root travels.
  double travelled = 0;
  const Vector3d start = motion.pose_at(0).root_position_m;
  for (double t = 0; t <= *motion.duration_s(); t += 0.1) {
    const Vector3d r = motion.pose_at(t).root_position_m;
    ASSERT_TRUE(r.allFinite());
    travelled = std::max(travelled, Vector3d(r.x() - start.x(), 0, r.z() - start.z()).norm());
    const std::vector<Vector3d> j = joints_at(motion, s, t);
    // Feet on the floor: the lowest point (a toe) near the performer's rest toe height, give
    // or take the steps' heel-toe roll; no sinking in, no floating (the clip has no jumps).
    const double low = lowest_point(motion, s, t);
    EXPECT_GT(low, kRestLow - 0.07) << t;
    EXPECT_LT(low, kRestLow + 0.07) << t;
  }
  EXPECT_GT(travelled, 1.0);
  // Past the end: the last pose.
  const core::Pose end = motion.pose_at(*motion.duration_s());
  const core::Pose after = motion.pose_at(*motion.duration_s() + 10);
  EXPECT_TRUE(end.root_position_m.isApprox(after.root_position_m, 1e-12));
}

// A walk longer than the workspace allows is shortened about its middle; max_path_m = 0 keeps it.
TEST_P(CmuTest, LongWalksStayInsideTheWorkspace) {
  const std::filesystem::path path = cmu_dir() / GetParam().file;
  REQUIRE_CMU_FILE(path);
  const core::Skeleton s = performer_skeleton();
  const BvhClip clip = load_bvh(path);
  BvhOptions keep;
  keep.max_path_m = 0;
  const BvhMotion fitted(clip, s), original(clip, s, keep);
  auto extent = [](const BvhMotion& m) {
    Vector3d lo = m.pose_at(0).root_position_m, hi = lo;
    for (double t = 0; t <= *m.duration_s(); t += 0.05) {
      lo = lo.cwiseMin(m.pose_at(t).root_position_m);
      hi = hi.cwiseMax(m.pose_at(t).root_position_m);
    }
    return std::pair{std::max(hi.x() - lo.x(), hi.z() - lo.z()), Vector3d(0.5 * (lo + hi))};
  };
  const auto [fitted_extent, fitted_centre] = extent(fitted);
  const auto [original_extent, original_centre] = extent(original);
  EXPECT_LE(fitted_extent, BvhOptions{}.max_path_m + 1e-6);
  EXPECT_NEAR(fitted_extent, std::min(original_extent, BvhOptions{}.max_path_m), 0.02);
  EXPECT_NEAR(fitted.path_scale(), std::min(1.0, BvhOptions{}.max_path_m / original_extent), 0.02);
  EXPECT_EQ(original.path_scale(), 1.0);
  // Still centred; heights and rotations untouched.
  EXPECT_NEAR(fitted_centre.x(), 0, 0.005);  // sampled every 0.05 s
  EXPECT_NEAR(fitted_centre.z(), 0, 0.005);
  for (double t : {0.5, 2.0, 4.0}) {
    EXPECT_NEAR(fitted.pose_at(t).root_position_m.y(), original.pose_at(t).root_position_m.y(),
                1e-12);
    EXPECT_TRUE(fitted.pose_at(t).local_rotations[3].isApprox(
        original.pose_at(t).local_rotations[3], 1e-12));
  }
}

INSTANTIATE_TEST_SUITE_P(Cmu, CmuTest, test::cmu_cases(), test::cmu_case_name);

// ---------------------------------------------------------------------------------------------
// A Daz-style file: centimetres, XYZ rotation order, T-pose, facing +z, tabs.

TEST(BvhDaz, MapsAndMovesTheLeftArm) {
  const core::Skeleton s = performer_skeleton();
  BvhOptions options;
  options.skip_t_pose = false;
  const BvhMotion motion(parse_bvh(daz_file(), "daz.bvh"), s, options);
  EXPECT_EQ(motion.scheme(), "daz");
  EXPECT_EQ(motion.unit(), BvhUnit::kCentimetre);
  EXPECT_FALSE(motion.skipped_t_pose());
  const BvhClip& clip = motion.clip();
  const std::map<std::string, std::string> expected = {
      {"pelvis", "hip"},         {"spine", "abdomen"}, {"chest", "chest"},
      {"neck", "neck"},          {"head", "head"},     {"upper_arm_l", "lShldr"},
      {"forearm_l", "lForeArm"}, {"hand_l", "lHand"},  {"upper_arm_r", "rShldr"},
      {"thigh_l", "lThigh"},     {"shin_l", "lShin"},  {"foot_l", "lFoot"},
      {"thigh_r", "rThigh"}};
  for (const auto& [link, joint] : expected) {
    const int l = s.find(link);
    ASSERT_GE(motion.mapping()[l], 0) << link;
    EXPECT_EQ(clip.joints[motion.mapping()[l]].name, joint) << link;
  }

  const int shoulder = s.find("upper_arm_l"), hand = s.find("hand_l");
  const double reach = s.links[s.find("upper_arm_l")].length_m() +
                       s.links[s.find("forearm_l")].length_m();  // shoulder to wrist
  auto rel = [&](int frame) {
    const std::vector<Vector3d> j = joints_at(motion, s, frame * kDazFrameTime);
    return Vector3d(j[hand] - j[shoulder]);
  };
  // T-pose: the arm horizontal, out to the left (+x).
  EXPECT_TRUE(rel(0).isApprox(Vector3d(reach, 0, 0), 1e-9)) << rel(0).transpose();
  // +90 about z raises the arm, -90 lowers it.
  EXPECT_NEAR(rel(1).y(), reach, 1e-9);
  EXPECT_NEAR(rel(2).y(), -reach, 1e-9);
  EXPECT_NEAR(rel(1).x(), 0, 1e-9);
  // 370 degrees is 10 degrees.
  const std::vector<Vector3d> a = joints_at(motion, s, 3 * kDazFrameTime);
  const std::vector<Vector3d> b = joints_at(motion, s, 4 * kDazFrameTime);
  for (int l = 0; l < s.size(); ++l)
    EXPECT_TRUE(a[l].isApprox(b[l], 1e-9)) << s.links[l].name;
  EXPECT_NEAR(rel(3).y(), reach * std::sin(10 * kPi / 180), 1e-9);
  // X 90 then Z 90: forward.
  EXPECT_TRUE(rel(5).isApprox(Vector3d(0, 0, reach), 1e-9)) << rel(5).transpose();
  // The right arm did not move; the T-pose puts it out to the right.
  const std::vector<Vector3d> j1 = joints_at(motion, s, kDazFrameTime);
  EXPECT_NEAR(j1[s.find("hand_r")].x() - j1[s.find("upper_arm_r")].x(), -reach, 1e-9);
  // Standing: the toes on the floor, as in the performer's rest pose.
  EXPECT_NEAR(lowest_point(motion, s, kDazFrameTime), kRestLow, 1e-9);
  EXPECT_NEAR(j1[s.find("foot_l")].y(), j1[s.find("foot_r")].y(), 1e-9);
}

// ---------------------------------------------------------------------------------------------
// A CMU (Motionbuilder) scheme file in inches, with a T-pose frame 0.

TEST(BvhCmuInch, SkipsTPoseAndInterpolates) {
  const core::Skeleton s = performer_skeleton();
  const BvhClip clip = parse_bvh(cmu_inch_file(), "inch.bvh");
  EXPECT_EQ(detect_unit(clip), BvhUnit::kInch);
  BvhOptions from_start;
  from_start.centre_path = false;  // root positions below are relative to the start
  const BvhMotion motion(clip, s, from_start);
  EXPECT_EQ(motion.scheme(), "cmu");
  EXPECT_EQ(motion.unit(), BvhUnit::kInch);
  EXPECT_TRUE(motion.skipped_t_pose());
  EXPECT_NEAR(*motion.duration_s(), 2 * kCmuFrameTime, 1e-12);
  EXPECT_EQ(clip.joints[motion.mapping()[s.find("upper_arm_l")]].name, "LeftArm");
  EXPECT_EQ(clip.joints[motion.mapping()[s.find("shin_r")]].name, "RightLeg");
  EXPECT_EQ(clip.joints[motion.mapping()[s.find("chest")]].name, "Spine");

  const int thigh = s.find("thigh_l"), shin = s.find("shin_l"), foot = s.find("foot_l");
  auto knee = [&](double t) {
    const std::vector<Vector3d> j = joints_at(motion, s, t);
    return angle_deg(j[shin] - j[thigh], j[foot] - j[shin]);
  };
  EXPECT_NEAR(knee(0), 0, 1e-6);
  EXPECT_NEAR(knee(kCmuFrameTime / 2), 30, 1e-6);
  EXPECT_NEAR(knee(kCmuFrameTime), 60, 1e-6);
  EXPECT_NEAR(knee(kCmuFrameTime * 1.5), 75, 1e-6);
  EXPECT_NEAR(knee(100), 90, 1e-6);
  // The shin bends backwards.
  const std::vector<Vector3d> j = joints_at(motion, s, kCmuFrameTime);
  EXPECT_LT(j[foot].z() - j[shin].z(), -0.1);
  // Root: starts at the start position, moves in metres; halfway between frames at half a frame.
  const Vector3d r0 = motion.pose_at(0).root_position_m;
  EXPECT_NEAR(r0.x(), 0, 1e-12);
  EXPECT_NEAR(r0.z(), 0, 1e-12);
  EXPECT_NEAR(lowest_point(motion, s, 0), kRestLow, 1e-9);  // standing on the floor
  const Vector3d r_half = motion.pose_at(kCmuFrameTime / 2).root_position_m;
  EXPECT_NEAR(r_half.x(), 5 * 0.0254, 1e-9);
  EXPECT_NEAR(r_half.z(), 10 * 0.0254, 1e-9);
  // Arms: lowered 60 degrees from the T-pose, on their sides.
  const std::vector<Vector3d> j0 = joints_at(motion, s, 0);
  const Vector3d arm = j0[s.find("forearm_l")] - j0[s.find("upper_arm_l")];
  EXPECT_NEAR(angle_deg(arm, Vector3d(1, 0, 0)), 60, 1e-6);
  EXPECT_LT(arm.y(), 0);

  BvhOptions keep;
  keep.skip_t_pose = false;
  keep.start_xz_m = Eigen::Vector2d(2, -3);
  keep.centre_path = false;  // the start, not the middle of the path, goes to start_xz_m
  const BvhMotion all(clip, s, keep);
  EXPECT_FALSE(all.skipped_t_pose());
  EXPECT_NEAR(*all.duration_s(), 3 * kCmuFrameTime, 1e-12);
  EXPECT_NEAR(all.pose_at(0).root_position_m.x(), 2, 1e-12);
  EXPECT_NEAR(all.pose_at(0).root_position_m.z(), -3, 1e-12);
}

// The same skeleton under other naming schemes: renamed joints ("ROOT old" / "JOINT old").
std::string renamed(std::string text, const std::map<std::string, std::string>& names) {
  for (const auto& [from, to] : names)
    for (const char* keyword : {"ROOT ", "JOINT "})
      for (size_t i = text.find(keyword + from + "\n"); i != std::string::npos;
           i = text.find(keyword + from + "\n", i + 1))
        text.replace(i + std::string(keyword).size(), from.size(), to);
  return text;
}

TEST(BvhSchemes, MixamoAndBiped) {
  const core::Skeleton s = performer_skeleton();
  const std::string base = cmu_inch_file();
  std::map<std::string, std::string> mixamo;
  for (const char* n :
       {"Hips",          "LeftUpLeg", "LeftLeg",      "LeftFoot", "LeftToeBase", "RightUpLeg",
        "RightLeg",      "RightFoot", "RightToeBase", "Spine",    "Spine1",      "Neck",
        "Neck1",         "Head",      "LeftShoulder", "LeftArm",  "LeftForeArm", "LeftHand",
        "RightShoulder", "RightArm",  "RightForeArm", "RightHand"})
    mixamo[n] = std::string("mixamorig:") + n;
  mixamo["LHipJoint"] = "mixamorig:LeftHipRoll";
  mixamo["RHipJoint"] = "mixamorig:RightHipRoll";
  mixamo["LowerBack"] = "mixamorig:LowerSpine";
  const BvhMotion m(parse_bvh(renamed(base, mixamo), "mixamo.bvh"), s);
  EXPECT_EQ(m.scheme(), "mixamo");
  EXPECT_EQ(m.clip().joints[m.mapping()[s.find("thigh_l")]].name, "mixamorig:LeftUpLeg");
  EXPECT_EQ(m.clip().joints[m.mapping()[s.find("spine")]].name, "mixamorig:Spine");
  EXPECT_EQ(m.clip().joints[m.mapping()[s.find("chest")]].name, "mixamorig:Spine1");

  const std::map<std::string, std::string> biped = {
      {"Hips", "Bip01 Pelvis"},         {"LHipJoint", "Bip01 L HipRoll"},
      {"RHipJoint", "Bip01 R HipRoll"}, {"LowerBack", "Bip01 LowerSpine"},
      {"LeftUpLeg", "Bip01 L Thigh"},   {"LeftLeg", "Bip01 L Calf"},
      {"LeftFoot", "Bip01 L Foot"},     {"LeftToeBase", "Bip01 L Toe0"},
      {"RightUpLeg", "Bip01 R Thigh"},  {"RightLeg", "Bip01 R Calf"},
      {"RightFoot", "Bip01 R Foot"},    {"RightToeBase", "Bip01 R Toe0"},
      {"Spine", "Bip01 Spine"},         {"Spine1", "Bip01 Spine1"},
      {"Neck", "Bip01 Neck"},           {"Neck1", "Bip01 Neck1"},
      {"Head", "Bip01 Head"},           {"LeftShoulder", "Bip01 L Clavicle"},
      {"LeftArm", "Bip01 L UpperArm"},  {"LeftForeArm", "Bip01 L Forearm"},
      {"LeftHand", "Bip01 L Hand"},     {"RightShoulder", "Bip01 R Clavicle"},
      {"RightArm", "Bip01 R UpperArm"}, {"RightForeArm", "Bip01 R Forearm"},
      {"RightHand", "Bip01 R Hand"}};
  const BvhMotion b(parse_bvh(renamed(base, biped), "biped.bvh"), s);
  EXPECT_EQ(b.scheme(), "biped");
  EXPECT_EQ(b.clip().joints[b.mapping()[s.find("upper_arm_r")]].name, "Bip01 R UpperArm");
  EXPECT_EQ(b.clip().joints[b.mapping()[s.find("shin_l")]].name, "Bip01 L Calf");
  EXPECT_EQ(b.clip().joints[b.mapping()[s.find("pelvis")]].name, "Bip01 Pelvis");
  // Same skeleton, same motion: the same poses whatever the names.
  const core::Pose pm = m.pose_at(0.02), pb = b.pose_at(0.02);
  for (int l = 0; l < s.size(); ++l)
    EXPECT_TRUE(pm.local_rotations[l].isApprox(pb.local_rotations[l], 1e-12)) << l;

  // Optional links missing (no hands, no feet, no spine): they follow their parents.
  const std::string no_hands = renamed(base, {{"LeftHand", "LeftPalm"},
                                              {"RightHand", "RightPalm"},
                                              {"LeftFoot", "LeftSole"},
                                              {"RightFoot", "RightSole"}});
  const BvhMotion h(parse_bvh(no_hands, "nohands.bvh"), s);
  EXPECT_EQ(h.mapping()[s.find("hand_l")], -1);
  EXPECT_EQ(h.mapping()[s.find("foot_r")], -1);
  EXPECT_TRUE(h.pose_at(0).local_rotations[s.find("hand_l")].isApprox(Quaterniond::Identity()));
}

// ---------------------------------------------------------------------------------------------
// A file in metres whose rest pose faces +x (its left is -z), generic names.

const char* const kFacingXHierarchy = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0.95 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 0.1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Chest
    {
      OFFSET 0 0.2 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT Neck
      {
        OFFSET 0 0.2 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT Head
        {
          OFFSET 0 0.1 0
          CHANNELS 3 Zrotation Xrotation Yrotation
          End Site
          {
            OFFSET 0 0.2 0
          }
        }
      }
      JOINT LeftUpperArm
      {
        OFFSET 0 0.17 -0.18
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT LeftLowerArm
        {
          OFFSET 0 0 -0.3
          CHANNELS 3 Zrotation Xrotation Yrotation
          JOINT LeftHand
          {
            OFFSET 0 0 -0.25
            CHANNELS 3 Zrotation Xrotation Yrotation
            End Site
            {
              OFFSET 0 0 -0.15
            }
          }
        }
      }
      JOINT RightUpperArm
      {
        OFFSET 0 0.17 0.18
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT RightLowerArm
        {
          OFFSET 0 0 0.3
          CHANNELS 3 Zrotation Xrotation Yrotation
          JOINT RightHand
          {
            OFFSET 0 0 0.25
            CHANNELS 3 Zrotation Xrotation Yrotation
            End Site
            {
              OFFSET 0 0 0.15
            }
          }
        }
      }
    }
  }
  JOINT LeftUpperLeg
  {
    OFFSET 0 -0.05 -0.1
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLowerLeg
    {
      OFFSET 0 -0.42 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftFoot
      {
        OFFSET 0 -0.42 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0.15 -0.06 0
        }
      }
    }
  }
  JOINT RightUpperLeg
  {
    OFFSET 0 -0.05 0.1
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightLowerLeg
    {
      OFFSET 0 -0.42 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT RightFoot
      {
        OFFSET 0 -0.42 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0.15 -0.06 0
        }
      }
    }
  }
}
)";

TEST(BvhFacing, RestFacingPlusXPlaysFacingPlusZ) {
  const core::Skeleton s = performer_skeleton();
  std::vector<Frame> frames(2);
  frames[0].root = Vector3d(0, 0, 0);
  frames[1].root = Vector3d(1, 0, 0);  // one metre forward, in the file's frame
  const BvhClip clip = parse_bvh(with_motion(kFacingXHierarchy, frames, 0.04), "facing-x.bvh");
  EXPECT_EQ(detect_unit(clip), BvhUnit::kMetre);
  BvhOptions from_start;
  from_start.centre_path = false;
  const BvhMotion motion(clip, s, from_start);
  EXPECT_EQ(motion.scheme(), "generic");
  EXPECT_FALSE(motion.skipped_t_pose());
  const std::vector<Vector3d> j = joints_at(motion, s, 0);
  EXPECT_GT(j[s.find("hand_l")].x(), 0.6);
  EXPECT_LT(j[s.find("hand_r")].x(), -0.6);
  EXPECT_NEAR(j[s.find("hand_l")].z(), 0, 1e-9);
  EXPECT_NEAR(j[s.find("thigh_l")].x(), 0.09, 1e-9);
  const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(s, motion.pose_at(0));
  const core::Link& foot = s.links[s.find("foot_l")];
  const Vector3d toe = t[s.find("foot_l")] * foot.tip_rest_m - j[s.find("foot_l")];
  EXPECT_GT(toe.z(), 0.1);  // feet point forward, +z
  // The pelvis keeps the target's rest orientation.
  EXPECT_TRUE(motion.pose_at(0).local_rotations[0].isApprox(Quaterniond::Identity(), 1e-9));
  // Forward in the file (+x) is forward for the performer (+z).
  const Vector3d r1 = motion.pose_at(0.04).root_position_m;
  EXPECT_NEAR(r1.z(), 1, 1e-9);
  EXPECT_NEAR(r1.x(), 0, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Joint names and broken input

TEST(BvhMotionNames, NormalizeJointName) {
  EXPECT_EQ(normalize_joint_name("mixamorig:LeftUpLeg"), "leftupleg");
  EXPECT_EQ(normalize_joint_name("Bip01 L UpperArm"), "lupperarm");
  EXPECT_EQ(normalize_joint_name("thigh_l"), "thighl");
}

// Clips the reader accepts from damaged files (the damage of tests/io/test_bvh.cpp,
// BvhParse.NeverCrashesOnDamagedInput) make a motion or a core::Error, never a crash.
TEST(BvhMotionErrors, NeverCrashesOnDamagedClips) {
  const std::string inch = cmu_inch_file();
  ti::test::for_each_damaged(inch, 3000, [](const std::string& s) {
    try {
      const io::BvhClip clip = io::parse_bvh(s, "damaged.bvh");
      try {
        const BvhMotion m(clip, performer_skeleton());
        (void)m.pose_at(0.01);
      } catch (const core::Error&) {
      }
    } catch (const core::Error&) {
    }
  });
}

TEST(BvhMotionErrors, UnknownSkeletonNamesTheMissingLink) {
  // The Daz file with its thighs renamed.
  std::string text = daz_file();
  text = replaced(text, "JOINT lThigh", "JOINT leg_a");
  text = replaced(text, "JOINT rThigh", "JOINT leg_b");
  const BvhClip clip = parse_bvh(text, "nothigh.bvh");
  const std::string message = ti::test::error_of([&] { BvhMotion m(clip, performer_skeleton()); });
  EXPECT_NE(message.find("nothigh.bvh"), std::string::npos) << message;
  EXPECT_NE(message.find("thigh_l"), std::string::npos) << message;
  EXPECT_NE(message.find("lThigh"), std::string::npos) << message;     // a name tried
  EXPECT_NE(message.find("LeftUpLeg"), std::string::npos) << message;  // from another scheme
  EXPECT_NE(message.find("leg_a"), std::string::npos) << message;      // the file's joints

  // No frames.
  const BvhClip empty = parse_bvh(replaced(replaced(kTiny, "Frames: 2", "Frames: 0"),
                                           "0 1 2 3 4 5 6 7 8\n0 1 2 3 4 5 6 7 8\n", ""),
                                  "empty.bvh");
  EXPECT_EQ(empty.frame_count, 0);
  EXPECT_ERROR_HAS(BvhMotion(empty, performer_skeleton()), "no frames");
}

}  // namespace
}  // namespace ti::studio
