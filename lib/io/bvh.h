// BVH (Biovision hierarchy) motion files: the file format, forward kinematics and length units.
//
// parse_bvh() reads any standard BVH file: a HIERARCHY of ROOT/JOINT nodes with OFFSET and
// CHANNELS (any number and order of X/Y/Zposition and X/Y/Zrotation channels per joint, typically
// 6 on the root and 3 elsewhere), End Site blocks, then MOTION with "Frames:" and "Frame Time:"
// and one line of channel values per frame. LF, CRLF or CR line endings, tabs or spaces. Rotations
// are in degrees and are applied in the order the CHANNELS line lists them (intrinsic: the local
// rotation is R = R_c1 * R_c2 * R_c3 for channels c1 c2 c3), after the joint's translation
// (OFFSET plus any position channels). Angles may wrap past 360 degrees.
//
// Errors throw core::Error naming the file (`name`) and the line, e.g.
// "walk.bvh:212: frame 3 has 93 values, the hierarchy declares 96 channels".
//
// Lengths are in the file's unit, which the file does not state: detect_unit() guesses it from
// the height of the rest pose (docs/bvh.md, "Units").
//
// Users: the studio plays a clip on its performer (studio/bvh_motion.h, BvhMotion); the tracker
// builds a skeleton from a clip's hierarchy (skeleton/bvh_skeleton.h).
//
// Thread-safety: BvhClip is a value type; the functions have no shared state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ti::io {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhClip::joints; parents precede children; -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // file units
  std::vector<BvhChannel> channels;
  int first_channel = 0;                    // index of its first value in a frame's values
  std::optional<Eigen::Vector3d> end_site;  // End Site offset, file units
};

struct BvhClip {
  std::string name;  // the name given to parse_bvh(), for messages
  std::vector<BvhJoint> joints;
  int channel_count = 0;
  int frame_count = 0;
  double frame_time_s = 0;
  std::vector<double> values;  // frame_count x channel_count, frame-major

  int find(std::string_view joint_name) const;  // -1 when absent
  // Global transform of every joint in file units at frame `frame` (0-based), the root's parent
  // being the identity: G_j = G_parent * Translation(offset + position channels) * rotations.
  std::vector<Eigen::Isometry3d> global_transforms(int frame) const;
  // The same for the rest pose (all channels zero).
  std::vector<Eigen::Isometry3d> rest_transforms() const;
};

BvhClip parse_bvh(std::string_view text, std::string_view name);
// Reads and parses a file; throws core::Error when it cannot be read.
BvhClip load_bvh(const std::filesystem::path& path);

// Length units a BVH file may use.
enum class BvhUnit { kAuto, kMetre, kCentimetre, kMillimetre, kInch, kFoot, kCmu };
// Metres per file unit of a unit (kCmu: 0.0254 / 0.45 m, the CMU ASF unit).
double metres_per_unit(BvhUnit unit);
// Guesses the unit from the rest-pose height of the skeleton (assumed to be an adult of 1.2 to
// 2.2 m). Throws core::Error when no unit gives a plausible height.
BvhUnit detect_unit(const BvhClip& clip);
std::string_view unit_name(BvhUnit unit);  // "m", "cm", "mm", "inch", "foot", "cmu", "auto"

// ---------------------------------------------------------------------------------------------
// Lower-level pieces, for code that works on clips directly (the studio's retargeting).

// Throws core::Error "BVH clip '<name>': ..." when a clip is inconsistent: no joints, a parent
// that does not precede its child (the root first, with parent -1), channels out of range, or not
// frame_count x channel_count values. Clips from parse_bvh() always pass; the BvhClip methods
// and detect_unit() check first.
void check_clip(const BvhClip& clip);
// Global transforms of a checked clip (check_clip(), not repeated here) for one frame's values
// (`values` points at channel_count numbers), or for the rest pose when `values` is nullptr.
std::vector<Eigen::Isometry3d> bvh_transforms(const BvhClip& clip, const double* values);
bool is_rotation(BvhChannel c);  // X, Y or Zrotation
// Height (highest minus lowest y over the joints and End Sites) and lowest y of the rest pose of
// a checked clip, in file units.
std::pair<double, double> rest_height_and_lowest(const BvhClip& clip);
// The character classes of the parser, ASCII only and independent of the locale, for code that
// compares joint names the same way: whitespace (space, tab, CR, LF, VT, FF), and 'A'-'Z' to
// lower case (other bytes unchanged).
bool is_bvh_space(char c);
char ascii_lower(char c);

}  // namespace ti::io
