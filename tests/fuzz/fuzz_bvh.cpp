// libFuzzer target for the BVH reader and the retargeting. Besides "no crash, no out-of-bounds
// read, no hang" (run it with AddressSanitizer) it checks that every file the reader accepts
// gives finite joint transforms, and that a motion built from it (when the skeleton maps)
// gives finite poses at any time. Build and run: docs/architecture.md, "Fuzzing".
#include <cmath>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "io/bvh.h"
#include "studio/bvh_motion.h"
#include "studio/performer_skeleton.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ti::io::BvhClip clip;
  try {
    clip = ti::io::parse_bvh(text, "fuzz.bvh");
  } catch (const ti::core::Error&) {
    return 0;
  }
  for (int f : {0, clip.frame_count - 1}) {
    if (f < 0 || f >= clip.frame_count)
      continue;  // a clip may have no frames (a hierarchy only)
    for (const auto& t : clip.global_transforms(f))
      if (!t.matrix().allFinite())
        __builtin_trap();
  }
  static const ti::core::Skeleton target = ti::studio::performer_skeleton();
  try {
    const ti::studio::BvhMotion motion(clip, target);
    for (double t : {0.0, 0.37, 1e9}) {
      const ti::core::Pose p = motion.pose_at(t);
      if (!p.root_position_m.allFinite())
        __builtin_trap();
      for (const auto& q : p.local_rotations)
        if (!q.coeffs().allFinite())
          __builtin_trap();
    }
  } catch (const ti::core::Error&) {
  }
  return 0;
}
