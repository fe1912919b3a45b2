// The MakeHuman base mesh (CC0) as the studio performer's body.
//
// load_makehuman(dir) reads, from a MakeHuman 1.x asset directory:
// - base.obj: the hm08 base mesh; only the faces of group `body` (the skin) are kept, quads split
//   into triangles, unused vertices dropped, units converted from decimetres to metres, the
//   feet put on the floor (y = 0) and the pelvis over the origin;
// - default.mhskel: the default skeleton (JSON): joint positions are the means of the vertices
//   each joint lists; the 17 studio links (performer_skeleton.h names) are built from its
//   bones (pelvis from the hip joints to spine04, spine spine04 -> spine02, chest
//   spine02 -> neck01, neck, head, upperarm01/02, lowerarm01/02, wrist to the middle finger's
//   tip, upperleg01/02, lowerleg01/02, foot to the middle toe's tip);
// - default_weights.mhw: skinning weights of 139 bones (JSON), each bone's weight going to the
//   studio link of its nearest mapped ancestor (fingers to the hand, face bones to the head),
//   four links per vertex at most.
// The mesh is then dressed with the studio's clothes (dress_body() in body.h).
//
// Errors (missing file, broken JSON or OBJ, a bone or joint the mapping needs, a weight that is
// not a number in 0..1) throw core::Error naming the file. The JSON files are read with OpenCV's
// reader after a pass that turns `null` into "" and \uXXXX escapes into UTF-8 and refuses
// integers of more than 9 digits, and the check of every file read with it (io/document.h),
// which refuses nesting deeper than 64 levels (which that reader cannot handle safely).
//
// Thread-safety: pure functions.
#pragma once

#include <filesystem>

#include "body.h"
#include "core/skeleton.h"

namespace ti::studio {

struct LoadedBody {
  core::Skeleton skeleton;
  BodyMesh body;
};

LoadedBody load_makehuman(const std::filesystem::path& dir);

}  // namespace ti::studio
