// One camera's calibration as a caps string field, and back, exactly.
//
//   model=pinhole-radtan;size=320x240;K=fx,fy,cx,cy;D=k1,k2,p1,p2,k3;R=r00,r01,...,r22;t=tx,ty,tz
//
// Numbers are printed as the shortest decimal that reads back to the same double, so
// parse(format(c)) == c bit for bit. R is row-major camera-to-world, t the camera centre (metres).
// Thread-safety: free functions without shared state.
#pragma once

#include <string>
#include <string_view>

#include "core/camera.h"

namespace ti::gst {

inline constexpr const char* kCameraModelName = "pinhole-radtan";

// Throws core::Error when a parameter is not finite (no parser would accept the text).
std::string format_calibration(const core::Camera& camera);
// Throws core::Error naming the key at fault.
core::Camera parse_calibration(std::string_view text);

}  // namespace ti::gst
