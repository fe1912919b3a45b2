#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "common/error_of.h"
#include "common/shared_data.h"
#include "core/error.h"
#include "io/bvh.h"
#include "io/skeleton_file.h"
#include "skeleton/bvh_skeleton.h"

namespace ti::skeleton {
namespace {

using Eigen::Vector3d;
using io::BvhUnit;

// A small body in cm: a root with three children (the spine has the most descendants), a wrist
// 0.5 mm from its main child (zero length), a hand whose two fingers tie, End Sites, and a tail
// without an End Site. The frame moves and turns joints: the rest pose ignores it.
constexpr const char* kBody = R"(HIERARCHY
ROOT Pelvis
{
  OFFSET 10 90 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftThigh
  {
    OFFSET 10 0 0
    JOINT LeftShin
    {
      OFFSET 0 -45 0
      End Site
      {
        OFFSET 0 -40 5
      }
    }
  }
  JOINT Spine
  {
    OFFSET 0 20 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT Neck
    {
      OFFSET 0 30 0
      JOINT Head
      {
        OFFSET 0 10 2
        End Site
        {
          OFFSET 0 20 0
        }
      }
    }
    JOINT LeftArm
    {
      OFFSET 15 25 0
      JOINT LeftWrist
      {
        OFFSET 30 0 0
        JOINT Hand
        {
          OFFSET 0.05 0 0
          JOINT Index
          {
            OFFSET 8 0 0
            End Site
            {
              OFFSET 5 0 0
            }
          }
          JOINT Middle
          {
            OFFSET 8 0 -2
            End Site
            {
              OFFSET 5 0 0
            }
          }
        }
        JOINT Thumb
        {
          OFFSET 0 0 0
          End Site
          {
            OFFSET 3 0 3
          }
        }
      }
    }
  }
  JOINT Tail
  {
    OFFSET 0 -5 -10
  }
}
MOTION
Frames: 1
Frame Time: 0.01
3 -2 7 30 45 60 10 20 30
)";

struct Expected {
  const char* name;
  int parent;
  Vector3d joint, tip;
  double radius;
};

void expect_links(const core::Skeleton& s, const std::vector<Expected>& expected) {
  ASSERT_EQ(s.size(), static_cast<int>(expected.size()));
  for (int i = 0; i < s.size(); ++i) {
    const core::Link& l = s.links[i];
    const Expected& e = expected[i];
    SCOPED_TRACE("link " + std::to_string(i) + " " + e.name);
    EXPECT_EQ(l.name, e.name);
    EXPECT_EQ(l.parent, e.parent);
    EXPECT_LT((l.joint_rest_m - e.joint).norm(), 1e-12) << l.joint_rest_m.transpose();
    EXPECT_LT((l.tip_rest_m - e.tip).norm(), 1e-12) << l.tip_rest_m.transpose();
    EXPECT_NEAR(l.radius_m, e.radius, 1e-12);
  }
}

// Highest minus lowest y over the joints and tips.
double height_m(const core::Skeleton& s) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const core::Link& l : s.links) {
    lo = std::min({lo, l.joint_rest_m.y(), l.tip_rest_m.y()});
    hi = std::max({hi, l.joint_rest_m.y(), l.tip_rest_m.y()});
  }
  return hi - lo;
}

TEST(BvhSkeleton, AHandWrittenBodyLinkByLink) {
  const io::BvhClip clip = io::parse_bvh(kBody, "body.bvh");
  ASSERT_EQ(io::detect_unit(clip), BvhUnit::kCentimetre);  // 165 units tall
  const core::Skeleton s = skeleton_from_bvh(clip);
  s.validate();
  // The radius is a quarter of the length, at least 3 cm. Absent: LeftWrist (0.5 mm from Hand,
  // its main child: Hand and Thumb hang from LeftArm) and Tail (no children, no End Site).
  expect_links(s,
               {
                   {"Pelvis", -1, {0.10, 0.90, 0}, {0.10, 1.10, 0}, 0.05},
                   {"LeftThigh", 0, {0.20, 0.90, 0}, {0.20, 0.45, 0}, 0.1125},
                   {"LeftShin", 1, {0.20, 0.45, 0}, {0.20, 0.05, 0.05}, 0.25 * std::sqrt(0.1625)},
                   // Main child LeftArm (5 descendants) rather than Neck (1).
                   {"Spine", 0, {0.10, 1.10, 0}, {0.25, 1.35, 0}, 0.25 * std::sqrt(0.085)},
                   {"Neck", 3, {0.10, 1.40, 0}, {0.10, 1.50, 0.02}, 0.03},
                   {"Head", 4, {0.10, 1.50, 0.02}, {0.10, 1.70, 0.02}, 0.05},
                   {"LeftArm", 3, {0.25, 1.35, 0}, {0.55, 1.35, 0}, 0.075},
                   // Index and Middle tie: the first.
                   {"Hand", 6, {0.5505, 1.35, 0}, {0.6305, 1.35, 0}, 0.03},
                   {"Index", 7, {0.6305, 1.35, 0}, {0.6805, 1.35, 0}, 0.03},
                   {"Middle", 7, {0.6305, 1.35, -0.02}, {0.6805, 1.35, -0.02}, 0.03},
                   {"Thumb", 6, {0.55, 1.35, 0}, {0.58, 1.35, 0.03}, 0.03},
               });
  EXPECT_EQ(skeleton_from_bvh(clip, {.unit = BvhUnit::kCentimetre}), s);
}

TEST(BvhSkeleton, TheUnitScalesPositionsAndTheZeroLengthTest) {
  const io::BvhClip clip = io::parse_bvh(kBody, "body.bvh");
  const core::Skeleton cm = skeleton_from_bvh(clip);
  // In mm: a tenth of the positions, the same links (the wrist is now 0.05 mm from Hand).
  const core::Skeleton mm = skeleton_from_bvh(clip, {.unit = BvhUnit::kMillimetre});
  ASSERT_EQ(mm.size(), cm.size());
  for (int i = 0; i < mm.size(); ++i) {
    EXPECT_EQ(mm.links[i].name, cm.links[i].name);
    EXPECT_EQ(mm.links[i].parent, cm.links[i].parent);
    EXPECT_LT((mm.links[i].joint_rest_m - 0.1 * cm.links[i].joint_rest_m).norm(), 1e-12);
    EXPECT_LT((mm.links[i].tip_rest_m - 0.1 * cm.links[i].tip_rest_m).norm(), 1e-12);
    EXPECT_EQ(mm.links[i].radius_m, 0.03);  // every link is shorter than 12 cm
  }
  // In m: the wrist is 5 cm long, so it is a link, the parent of Hand and Thumb; the radii are
  // at most 15 cm.
  const core::Skeleton m = skeleton_from_bvh(clip, {.unit = BvhUnit::kMetre});
  ASSERT_EQ(m.size(), cm.size() + 1);
  const int wrist = m.find("LeftWrist");
  ASSERT_GE(wrist, 0);
  EXPECT_EQ(m.links[wrist].parent, m.find("LeftArm"));
  EXPECT_EQ(m.links[m.find("Hand")].parent, wrist);
  EXPECT_EQ(m.links[m.find("Thumb")].parent, wrist);
  EXPECT_LT((m.links[wrist].joint_rest_m - Vector3d(55, 135, 0)).norm(), 1e-12);
  EXPECT_LT((m.links[wrist].tip_rest_m - Vector3d(55.05, 135, 0)).norm(), 1e-12);
  EXPECT_NEAR(m.links[wrist].radius_m, 0.03, 1e-15);
  EXPECT_EQ(m.links[m.find("Pelvis")].radius_m, 0.15);
}

TEST(BvhSkeleton, RadiusOptions) {
  const io::BvhClip clip = io::parse_bvh(kBody, "body.bvh");
  const core::Skeleton s = skeleton_from_bvh(
      clip, {.default_radius_ratio = 0.5, .min_radius_m = 0.01, .max_radius_m = 0.12});
  EXPECT_NEAR(s.links[s.find("Pelvis")].radius_m, 0.10, 1e-12);     // 0.5 x 20 cm
  EXPECT_NEAR(s.links[s.find("LeftThigh")].radius_m, 0.12, 1e-12);  // 22.5 cm, clamped
  EXPECT_NEAR(s.links[s.find("Index")].radius_m, 0.025, 1e-12);     // 0.5 x 5 cm
  EXPECT_NEAR(s.links[s.find("Thumb")].radius_m, 0.5 * std::sqrt(0.0018), 1e-12);
}

// A zero-length root (Hips: its main child Back starts where it does), as in the CMU files.
TEST(BvhSkeleton, AZeroLengthRootGivesWayToTheFirstLinkDownItsMainChildren) {
  const io::BvhClip clip = io::parse_bvh(R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 95 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LHip
  {
    OFFSET 0 0 0
    JOINT LKnee
    {
      OFFSET 10 -45 0
      End Site
      {
        OFFSET 0 -45 0
      }
    }
  }
  JOINT Back
  {
    OFFSET 0 0 0
    JOINT Chest
    {
      OFFSET 0 30 0
      JOINT Head
      {
        OFFSET 0 30 0
        End Site
        {
          OFFSET 0 20 0
        }
      }
    }
  }
}
MOTION
Frames: 0
Frame Time: 0.01
)",
                                         "hips.bvh");
  const core::Skeleton s = skeleton_from_bvh(clip);
  s.validate();
  // Back is the root link, first; LHip, which has no ancestor that is a link, hangs from it.
  expect_links(s, {
                      {"Back", -1, {0, 0.95, 0}, {0, 1.25, 0}, 0.075},
                      {"LHip", 0, {0, 0.95, 0}, {0.10, 0.50, 0}, 0.25 * std::sqrt(0.2125)},
                      {"LKnee", 1, {0.10, 0.50, 0}, {0.10, 0.05, 0}, 0.1125},
                      {"Chest", 0, {0, 1.25, 0}, {0, 1.55, 0}, 0.075},
                      {"Head", 3, {0, 1.55, 0}, {0, 1.75, 0}, 0.05},
                  });
}

TEST(BvhSkeleton, WithoutALinkDownTheMainChildrenTheFirstLinkIsTheRoot) {
  // Root's main child A (one descendant) and A's A2 are zero-length, and so is A2's End Site.
  const io::BvhClip clip = io::parse_bvh(R"(HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT A
  {
    OFFSET 0 0 0
    JOINT A2
    {
      OFFSET 0 0 0
      End Site
      {
        OFFSET 0 0 0
      }
    }
  }
  JOINT B
  {
    OFFSET 0 0 0
    End Site
    {
      OFFSET 0 170 0
    }
  }
}
MOTION
Frames: 0
Frame Time: 0.01
)",
                                         "stick.bvh");
  expect_links(skeleton_from_bvh(clip), {{"B", -1, {0, 0, 0}, {0, 1.7, 0}, 0.15}});
}

TEST(BvhSkeleton, Errors) {
  // Nothing of non-zero length in cm: the root 0.5 mm from its main child Stub (tied with Leaf),
  // Stub's End Site where it is, Leaf without one.
  const io::BvhClip dot = io::parse_bvh(R"(HIERARCHY
ROOT Dot
{
  OFFSET 0 100 0
  JOINT Stub
  {
    OFFSET 0.05 0 0
    End Site
    {
      OFFSET 0 0 0
    }
  }
  JOINT Leaf
  {
    OFFSET 0 0 -0.05
  }
}
MOTION
Frames: 0
Frame Time: 0.01
)",
                                        "dot.bvh");
  EXPECT_ERROR_HAS(skeleton_from_bvh(dot, {.unit = BvhUnit::kCentimetre}),
                   "skeleton from BVH clip 'dot.bvh': no link of non-zero length");
  EXPECT_EQ(skeleton_from_bvh(dot, {.unit = BvhUnit::kMetre}).size(), 1);  // Dot, 5 cm in m
  // kAuto: no unit makes it an adult.
  EXPECT_ERROR_HAS(skeleton_from_bvh(dot), "dot.bvh");
  EXPECT_ERROR_HAS(skeleton_from_bvh(dot), "not an adult's height");

  const io::BvhClip body = io::parse_bvh(kBody, "body.bvh");
  EXPECT_ERROR_HAS(skeleton_from_bvh(body, {.default_radius_ratio = 0}),
                   "skeleton from BVH clip 'body.bvh': default_radius_ratio");
  EXPECT_ERROR_HAS(skeleton_from_bvh(body, {.min_radius_m = 0}), "radius range");
  EXPECT_ERROR_HAS(skeleton_from_bvh(body, {.min_radius_m = 0.2}), "radius range");

  // An inconsistent hand-built clip, and one whose names repeat (the parser refuses both).
  io::BvhClip broken = body;
  broken.joints[1].parent = 5;
  EXPECT_ERROR_HAS(skeleton_from_bvh(broken), "BVH clip 'body.bvh'");
  io::BvhClip twins = body;
  twins.joints[2].name = twins.joints[1].name;
  EXPECT_ERROR_HAS(skeleton_from_bvh(twins),
                   "skeleton from BVH clip 'body.bvh': skeleton: link 2 'LeftThigh': the name "
                   "repeats");
}

// A link's name is a key of the pose file: a joint name with other characters is changed.
TEST(BvhSkeleton, JointNamesBecomeLinkNames) {
  io::BvhClip clip = io::parse_bvh(kBody, "body.bvh");
  clip.joints[0].name = "mixamorig:Hips";
  clip.joints[1].name = "2nd thigh";
  clip.joints[2].name = "Shin\xc3\xa9" + std::string(80, 'x');
  const core::Skeleton s = skeleton_from_bvh(clip);
  EXPECT_EQ(s.links[0].name, "mixamorig_Hips");
  EXPECT_EQ(s.links[1].name, "_2nd thigh");
  EXPECT_EQ(s.links[2].name, "Shin__" + std::string(58, 'x'));
  const core::Pose rest = core::Pose::rest(s);
  EXPECT_EQ(io::parse_pose_json(io::write_pose_json(s, rest), "p.json", s).root_position_m,
            rest.root_position_m);
  clip.joints[1].name = "mixamorig_Hips";
  EXPECT_ERROR_HAS(skeleton_from_bvh(clip), "'mixamorig_Hips': the name repeats");
}

// The CMU hierarchy (131_01 and 131_02 share it) has 31 joints; 4 are zero-length (Hips, whose
// main child lowerback has offset 0; Chest2, whose main child LeftCollar (6 descendants, tied with
// RightCollar) has offset 0; LeftWrist and RightWrist, whose main children lhand and rhand have
// offset 0), which leaves 27 links, lowerback the root.
TEST(BvhSkeleton, TheCmuFiles) {
  for (const char* file : {"131_01.bvh", "131_02.bvh"}) {
    SCOPED_TRACE(file);
    const std::filesystem::path path = test::shared_data("mocap/cmu") / file;
    TI_REQUIRE_SHARED_DATA(path);
    const io::BvhClip clip = io::load_bvh(path);
    ASSERT_EQ(clip.joints.size(), 31u);
    ASSERT_EQ(io::detect_unit(clip), BvhUnit::kCmu);
    const core::Skeleton s = skeleton_from_bvh(clip);
    EXPECT_NO_THROW(s.validate());
    EXPECT_EQ(s.size(), 27);
    EXPECT_EQ(s.links[0].name, "lowerback");
    for (const char* absent : {"Hips", "Chest2", "LeftWrist", "RightWrist"})
      EXPECT_EQ(s.find(absent), -1) << absent;
    for (const char* child : {"LHipJoint", "RHipJoint"})
      EXPECT_EQ(s.links[s.require(child, "test")].parent, 0) << child;
    for (const char* child : {"lowerneck", "LeftCollar", "RightCollar"})
      EXPECT_EQ(s.links[s.require(child, "test")].parent, s.find("Chest")) << child;
    for (const char* child : {"lhand", "LThumb"})
      EXPECT_EQ(s.links[s.require(child, "test")].parent, s.find("LeftElbow")) << child;
    // Every link starts at its joint's rest position, in metres (CMU units of 1/0.45 inch).
    const std::vector<Eigen::Isometry3d> rest = clip.rest_transforms();
    for (const core::Link& l : s.links)
      EXPECT_LT((l.joint_rest_m - rest[clip.find(l.name)].translation() * (0.0254 / 0.45)).norm(),
                1e-12)
          << l.name;
    const double height = height_m(s);
    EXPECT_GT(height, 1.2);
    EXPECT_LT(height, 2.2);
    EXPECT_EQ(io::parse_skeleton_json(io::write_skeleton_json(s), file), s);
  }
}

}  // namespace
}  // namespace ti::skeleton
