#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "common/error_of.h"
#include "common/shared_data.h"
#include "core/error.h"
#include "studio/bvh.h"
#include "studio/performer_skeleton.h"

namespace ti::studio {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Helpers

std::filesystem::path cmu_dir() {
  return ti::test::shared_data("mocap/cmu");
}

#define REQUIRE_CMU_FILE(path) TI_REQUIRE_SHARED_DATA(path)

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string crlf(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n')
      out += '\r';
    out += c;
  }
  return out;
}

// One frame of a synthetic file: rotations (degrees, in the joint's channel order) per joint,
// the root's position channels.
struct Frame {
  Vector3d root = Vector3d::Zero();
  std::map<std::string, std::vector<double>> rotations;
};

// `hierarchy` (HIERARCHY ... ) followed by a MOTION section with `frames`. Every joint has its
// position channels (if any) first, then its rotation channels.
std::string with_motion(const std::string& hierarchy, const std::vector<Frame>& frames,
                        double frame_time) {
  const BvhClip layout = parse_bvh(hierarchy + "MOTION\nFrames: 0\nFrame Time: 1\n", "layout");
  std::ostringstream out;
  out.precision(17);
  out << hierarchy << "MOTION\nFrames: " << frames.size() << "\nFrame Time: " << frame_time << "\n";
  for (const Frame& f : frames) {
    std::vector<double> v(layout.channel_count, 0.0);
    for (const BvhJoint& j : layout.joints) {
      int rot = 0;
      for (size_t k = 0; k < j.channels.size(); ++k) {
        const int c = static_cast<int>(j.channels[k]);
        double value = 0;
        if (c < 3) {
          if (j.parent < 0)
            value = f.root[c];
        } else {
          const auto it = f.rotations.find(j.name);
          if (it != f.rotations.end() && rot < static_cast<int>(it->second.size()))
            value = it->second[rot];
          ++rot;
        }
        v[j.first_channel + k] = value;
      }
    }
    for (size_t i = 0; i < v.size(); ++i)
      out << (i ? " " : "") << v[i];
    out << "\n";
  }
  return out.str();
}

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

struct CmuCase {
  const char* file;
  int frames;
};

void PrintTo(const CmuCase& c, std::ostream* os) {
  *os << c.file;
}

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

INSTANTIATE_TEST_SUITE_P(Cmu, CmuTest,
                         ::testing::Values(CmuCase{"131_01.bvh", 994}, CmuCase{"131_02.bvh", 1247}),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

// ---------------------------------------------------------------------------------------------
// A Daz-style file: centimetres, XYZ rotation order, T-pose, facing +z, tabs.

const char* const kDazHierarchy = R"(HIERARCHY
ROOT hip
{
	OFFSET 0 100 0
	CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
	JOINT abdomen
	{
		OFFSET 0 8 0
		CHANNELS 3 Xrotation Yrotation Zrotation
		JOINT chest
		{
			OFFSET 0 20 0
			CHANNELS 3 Xrotation Yrotation Zrotation
			JOINT neck
			{
				OFFSET 0 22 0
				CHANNELS 3 Xrotation Yrotation Zrotation
				JOINT head
				{
					OFFSET 0 8 0
					CHANNELS 3 Xrotation Yrotation Zrotation
					End Site
					{
						OFFSET 0 20 0
					}
				}
			}
			JOINT lCollar
			{
				OFFSET 4 18 0
				CHANNELS 3 Xrotation Yrotation Zrotation
				JOINT lShldr
				{
					OFFSET 12 0 0
					CHANNELS 3 Xrotation Yrotation Zrotation
					JOINT lForeArm
					{
						OFFSET 28 0 0
						CHANNELS 3 Xrotation Yrotation Zrotation
						JOINT lHand
						{
							OFFSET 25 0 0
							CHANNELS 3 Xrotation Yrotation Zrotation
							End Site
							{
								OFFSET 18 0 0
							}
						}
					}
				}
			}
			JOINT rCollar
			{
				OFFSET -4 18 0
				CHANNELS 3 Xrotation Yrotation Zrotation
				JOINT rShldr
				{
					OFFSET -12 0 0
					CHANNELS 3 Xrotation Yrotation Zrotation
					JOINT rForeArm
					{
						OFFSET -28 0 0
						CHANNELS 3 Xrotation Yrotation Zrotation
						JOINT rHand
						{
							OFFSET -25 0 0
							CHANNELS 3 Xrotation Yrotation Zrotation
							End Site
							{
								OFFSET -18 0 0
							}
						}
					}
				}
			}
		}
	}
	JOINT lButtock
	{
		OFFSET 9 -4 0
		CHANNELS 3 Xrotation Yrotation Zrotation
		JOINT lThigh
		{
			OFFSET 0 0 0
			CHANNELS 3 Xrotation Yrotation Zrotation
			JOINT lShin
			{
				OFFSET 0 -44 0
				CHANNELS 3 Xrotation Yrotation Zrotation
				JOINT lFoot
				{
					OFFSET 0 -44 0
					CHANNELS 3 Xrotation Yrotation Zrotation
					End Site
					{
						OFFSET 0 -8 14
					}
				}
			}
		}
	}
	JOINT rButtock
	{
		OFFSET -9 -4 0
		CHANNELS 3 Xrotation Yrotation Zrotation
		JOINT rThigh
		{
			OFFSET 0 0 0
			CHANNELS 3 Xrotation Yrotation Zrotation
			JOINT rShin
			{
				OFFSET 0 -44 0
				CHANNELS 3 Xrotation Yrotation Zrotation
				JOINT rFoot
				{
					OFFSET 0 -44 0
					CHANNELS 3 Xrotation Yrotation Zrotation
					End Site
					{
						OFFSET 0 -8 14
					}
				}
			}
		}
	}
}
)";

constexpr double kDazFrameTime = 1.0 / 30;

std::string daz_file() {
  std::vector<Frame> frames(6);
  for (Frame& f : frames)
    f.root = Vector3d(0, 100, 0);
  frames[1].rotations["lShldr"] = {0, 0, 90};   // raised
  frames[2].rotations["lShldr"] = {0, 0, -90};  // lowered
  frames[3].rotations["lShldr"] = {0, 0, 10};
  frames[4].rotations["lShldr"] = {0, 0, 370};
  frames[5].rotations["lShldr"] = {90, 0, 90};  // X then Z (intrinsic): forward
  return crlf(with_motion(kDazHierarchy, frames, kDazFrameTime));
}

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

const char* const kCmuInchHierarchy = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LHipJoint
  {
    OFFSET 0 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT LeftUpLeg
    {
      OFFSET 3.5 -2 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT LeftLeg
      {
        OFFSET 0 -17 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT LeftFoot
        {
          OFFSET 0 -17 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT LeftToeBase
          {
            OFFSET 0 -3 4
            CHANNELS 3 Zrotation Yrotation Xrotation
            End Site
            {
              OFFSET 0 0 2
            }
          }
        }
      }
    }
  }
  JOINT RHipJoint
  {
    OFFSET 0 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT RightUpLeg
    {
      OFFSET -3.5 -2 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT RightLeg
      {
        OFFSET 0 -17 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT RightFoot
        {
          OFFSET 0 -17 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT RightToeBase
          {
            OFFSET 0 -3 4
            CHANNELS 3 Zrotation Yrotation Xrotation
            End Site
            {
              OFFSET 0 0 2
            }
          }
        }
      }
    }
  }
  JOINT LowerBack
  {
    OFFSET 0 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT Spine
    {
      OFFSET 0 4 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      JOINT Spine1
      {
        OFFSET 0 4 0
        CHANNELS 3 Zrotation Yrotation Xrotation
        JOINT Neck
        {
          OFFSET 0 0 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT Neck1
          {
            OFFSET 0 3 0
            CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT Head
            {
              OFFSET 0 3 0
              CHANNELS 3 Zrotation Yrotation Xrotation
              End Site
              {
                OFFSET 0 7 0
              }
            }
          }
        }
        JOINT LeftShoulder
        {
          OFFSET 1 3 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT LeftArm
          {
            OFFSET 5 0 0
            CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT LeftForeArm
            {
              OFFSET 11 0 0
              CHANNELS 3 Zrotation Yrotation Xrotation
              JOINT LeftHand
              {
                OFFSET 10 0 0
                CHANNELS 3 Zrotation Yrotation Xrotation
                End Site
                {
                  OFFSET 6 0 0
                }
              }
            }
          }
        }
        JOINT RightShoulder
        {
          OFFSET -1 3 0
          CHANNELS 3 Zrotation Yrotation Xrotation
          JOINT RightArm
          {
            OFFSET -5 0 0
            CHANNELS 3 Zrotation Yrotation Xrotation
            JOINT RightForeArm
            {
              OFFSET -11 0 0
              CHANNELS 3 Zrotation Yrotation Xrotation
              JOINT RightHand
              {
                OFFSET -10 0 0
                CHANNELS 3 Zrotation Yrotation Xrotation
                End Site
                {
                  OFFSET -6 0 0
                }
              }
            }
          }
        }
      }
    }
  }
}
)";

constexpr double kCmuFrameTime = 1.0 / 30;

std::string cmu_inch_file() {
  std::vector<Frame> frames(4);
  for (Frame& f : frames)
    f.root = Vector3d(0, 39, 0);  // standing on y = 0
  for (int i = 1; i < 4; ++i) {
    frames[i].rotations["LeftArm"] = {-60};  // arms down (about z)
    frames[i].rotations["RightArm"] = {60};
  }
  frames[2].rotations["LeftLeg"] = {0, 0, 60};  // knee bent 60 degrees (about x)
  frames[2].root = Vector3d(10, 39, 20);
  frames[3].rotations["LeftLeg"] = {0, 0, 90};
  return with_motion(kCmuInchHierarchy, frames, kCmuFrameTime);
}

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
// Parsing details and broken input

const char* const kTiny = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 1 2 3 4 5 6 7 8
0 1 2 3 4 5 6 7 8
)";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i != std::string::npos)
    s.replace(i, from.size(), to);
  return s;
}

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
  EXPECT_EQ(normalize_joint_name("mixamorig:LeftUpLeg"), "leftupleg");
  EXPECT_EQ(normalize_joint_name("Bip01 L UpperArm"), "lupperarm");
  EXPECT_EQ(normalize_joint_name("thigh_l"), "thighl");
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
  uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  const char bytes[] = {'{', '}', ' ', '\n', '\r', '\t', '0', '-', '.', 'e', 'x', '\0', '9'};
  for (int i = 0; i < 3000; ++i) {
    std::string s = inch;
    for (int k = 0; k < 3; ++k)
      s[next() % s.size()] = bytes[next() % sizeof(bytes)];
    try {
      const BvhClip clip = parse_bvh(s, "damaged.bvh");
      EXPECT_EQ(clip.values.size(),
                static_cast<size_t>(clip.frame_count) * static_cast<size_t>(clip.channel_count));
      try {
        const BvhMotion m(clip, performer_skeleton());
        (void)m.pose_at(0.01);
      } catch (const core::Error&) {
      }
    } catch (const core::Error&) {
    }
  }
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
