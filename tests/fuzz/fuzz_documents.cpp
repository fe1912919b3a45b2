// libFuzzer target for the documents read with OpenCV's FileStorage (lib/io/document.h): the rig
// file (YAML, lib/io/rig_file.h), the skeleton file and the pose file (JSON,
// lib/io/skeleton_file.h). The first byte picks the reader, the rest is the document:
// - 0: the rig file. An accepted rig must be written again (rig_to_yaml validates it first) and
//   read back equal, bit for bit;
// - 1: the skeleton file. An accepted skeleton must be valid and read back equal from what
//   write_skeleton_json makes of it, and so must its rest pose through the pose file;
// - 2: the pose file, of the performer's skeleton (lib/studio/performer_skeleton.h). An accepted
//   pose has one unit quaternion per link and reads back equal (rotations to the last bits);
// - 3: the nesting check and the integer rewriting alone, in JSON or YAML (bit 2 of the first
//   byte): a prepared document must have the depth the check measured, at most kMaxNesting.
// Every reader must accept the document or throw core::Error; nothing else may escape.
// Seeds: tests/fuzz/corpus/fuzz_documents (made by tests/fuzz/make_corpus.sh).
#include <cmath>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "core/rig.h"
#include "core/skeleton.h"
#include "io/document.h"
#include "io/rig_file.h"
#include "io/skeleton_file.h"
#include "studio/performer_skeleton.h"

namespace {

void check(bool ok) {
  if (!ok)
    __builtin_trap();
}

// The reader normalises each quaternion it reads, and normalising a unit quaternion again may
// change its last bits: rotations compare within 1e-15 (a few units in the last place of 1),
// positions exactly.
bool same_pose(const ti::core::Pose& a, const ti::core::Pose& b) {
  if (a.root_position_m != b.root_position_m ||
      a.local_rotations.size() != b.local_rotations.size())
    return false;
  for (std::size_t i = 0; i < a.local_rotations.size(); ++i)
    if ((a.local_rotations[i].coeffs() - b.local_rotations[i].coeffs()).cwiseAbs().maxCoeff() >
        1e-15)
      return false;
  return true;
}

void rig(const std::string& text) {
  ti::core::Rig rig;
  try {
    rig = ti::io::parse_rig(text, "fuzz.yaml");
  } catch (const ti::core::Error&) {
    return;
  }
  check(ti::io::parse_rig(ti::io::rig_to_yaml(rig), "again.yaml") == rig);
}

void skeleton(const std::string& text) {
  ti::core::Skeleton skeleton;
  try {
    skeleton = ti::io::parse_skeleton_json(text, "fuzz.json");
  } catch (const ti::core::Error&) {
    return;
  }
  skeleton.validate();  // throws, and so stops the run, if the reader let an invalid one through
  check(ti::io::parse_skeleton_json(ti::io::write_skeleton_json(skeleton), "again.json") ==
        skeleton);
  const ti::core::Pose rest = ti::core::Pose::rest(skeleton);
  check(same_pose(
      ti::io::parse_pose_json(ti::io::write_pose_json(skeleton, rest), "pose.json", skeleton),
      rest));
}

void pose(const std::string& text) {
  static const ti::core::Skeleton performer = ti::studio::performer_skeleton();
  ti::core::Pose pose;
  try {
    pose = ti::io::parse_pose_json(text, "fuzz.json", performer);
  } catch (const ti::core::Error&) {
    return;
  }
  check(pose.local_rotations.size() == performer.links.size());
  check(pose.root_position_m.allFinite());
  for (const auto& q : pose.local_rotations)
    check(std::abs(q.norm() - 1.0) <= 1e-3);
  check(same_pose(
      ti::io::parse_pose_json(ti::io::write_pose_json(performer, pose), "again.json", performer),
      pose));
}

void nesting(const std::string& text, ti::io::Syntax syntax) {
  int depth = 0;
  std::string prepared;
  try {
    depth = ti::io::nesting_depth(text, "fuzz", syntax);
    prepared = ti::io::prepare_document(text, "fuzz", syntax);
  } catch (const ti::core::Error&) {
    return;
  }
  check(depth <= ti::io::kMaxNesting);
  check(ti::io::nesting_depth(prepared, "prepared", syntax) == depth);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1)
    return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] & 3) {
    case 0:
      rig(text);
      break;
    case 1:
      skeleton(text);
      break;
    case 2:
      pose(text);
      break;
    default:
      nesting(text, data[0] & 4 ? ti::io::Syntax::kYaml : ti::io::Syntax::kJson);
  }
  return 0;
}
