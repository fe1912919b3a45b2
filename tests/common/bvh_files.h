// BVH test files shared by the parser's tests (tests/io/test_bvh.cpp) and the retargeting's
// (tests/studio/test_bvh_motion.cpp): the CMU clips in the shared data, and synthetic files (a
// Daz-style one in centimetres, a CMU-scheme one in inches, a tiny one) written from a hierarchy
// and per-frame rotations.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/shared_data.h"
#include "io/bvh.h"

namespace ti::test {

inline std::filesystem::path cmu_dir() {
  return shared_data("mocap/cmu");
}

#define REQUIRE_CMU_FILE(path) TI_REQUIRE_SHARED_DATA(path)

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `text` with three bytes replaced, `count` times, by the same deterministic sequence each run:
// f(damaged text) for every one.
template <class F>
void for_each_damaged(const std::string& text, int count, F f) {
  std::uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  const char bytes[] = {'{', '}', ' ', '\n', '\r', '\t', '0', '-', '.', 'e', 'x', '\0', '9'};
  for (int i = 0; i < count; ++i) {
    std::string s = text;
    for (int k = 0; k < 3; ++k)
      s[next() % s.size()] = bytes[next() % sizeof(bytes)];
    f(s);
  }
}

inline std::string crlf(const std::string& s) {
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
  Eigen::Vector3d root = Eigen::Vector3d::Zero();
  std::map<std::string, std::vector<double>> rotations;
};

// `hierarchy` (HIERARCHY ... ) followed by a MOTION section with `frames`. Every joint has its
// position channels (if any) first, then its rotation channels.
inline std::string with_motion(const std::string& hierarchy, const std::vector<Frame>& frames,
                               double frame_time) {
  const io::BvhClip layout =
      io::parse_bvh(hierarchy + "MOTION\nFrames: 0\nFrame Time: 1\n", "layout");
  std::ostringstream out;
  out.precision(17);
  out << hierarchy << "MOTION\nFrames: " << frames.size() << "\nFrame Time: " << frame_time << "\n";
  for (const Frame& f : frames) {
    std::vector<double> v(layout.channel_count, 0.0);
    for (const io::BvhJoint& j : layout.joints) {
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

// The CMU clips (cgspeed conversion) and their frame counts.
struct CmuCase {
  const char* file;
  int frames;
};

inline void PrintTo(const CmuCase& c, std::ostream* os) {
  *os << c.file;
}

inline auto cmu_cases() {
  return ::testing::Values(CmuCase{"131_01.bvh", 994}, CmuCase{"131_02.bvh", 1247});
}

inline std::string cmu_case_name(const ::testing::TestParamInfo<CmuCase>& info) {
  std::string n = info.param.file;
  return n.substr(0, n.find('.'));
}

// A Daz-style file: centimetres, XYZ rotation order, T-pose, facing +z, tabs.
inline constexpr const char kDazHierarchy[] = R"(HIERARCHY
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

inline constexpr double kDazFrameTime = 1.0 / 30;

inline std::string daz_file() {
  std::vector<Frame> frames(6);
  for (Frame& f : frames)
    f.root = Eigen::Vector3d(0, 100, 0);
  frames[1].rotations["lShldr"] = {0, 0, 90};   // raised
  frames[2].rotations["lShldr"] = {0, 0, -90};  // lowered
  frames[3].rotations["lShldr"] = {0, 0, 10};
  frames[4].rotations["lShldr"] = {0, 0, 370};
  frames[5].rotations["lShldr"] = {90, 0, 90};  // X then Z (intrinsic): forward
  return crlf(with_motion(kDazHierarchy, frames, kDazFrameTime));
}

// A CMU (Motionbuilder) scheme file in inches, with a T-pose frame 0.
inline constexpr const char kCmuInchHierarchy[] = R"(HIERARCHY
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

inline constexpr double kCmuFrameTime = 1.0 / 30;

inline std::string cmu_inch_file() {
  std::vector<Frame> frames(4);
  for (Frame& f : frames)
    f.root = Eigen::Vector3d(0, 39, 0);  // standing on y = 0
  for (int i = 1; i < 4; ++i) {
    frames[i].rotations["LeftArm"] = {-60};  // arms down (about z)
    frames[i].rotations["RightArm"] = {60};
  }
  frames[2].rotations["LeftLeg"] = {0, 0, 60};  // knee bent 60 degrees (about x)
  frames[2].root = Eigen::Vector3d(10, 39, 20);
  frames[3].rotations["LeftLeg"] = {0, 0, 90};
  return with_motion(kCmuInchHierarchy, frames, kCmuFrameTime);
}

// A two-joint file, 20 units tall, of two frames.
inline constexpr const char kTiny[] = R"(HIERARCHY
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

// `s` with the first `from` replaced by `to`; a failed expectation when `from` is not there.
inline std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i != std::string::npos)
    s.replace(i, from.size(), to);
  return s;
}

}  // namespace ti::test
