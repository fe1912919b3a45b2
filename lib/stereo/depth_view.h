// A picture of a depth + colour frame, for people: depth through a colour map (near = warm,
// far = cool, no data = black), the registered colour, or both side by side.
//
// Thread-safety: pure function.
#pragma once

#include <opencv2/core.hpp>

#include "core/rgbd_frame.h"

namespace ti::stereo {

enum class DepthViewMode { kDepth, kColour, kSideBySide };

struct DepthViewOptions {
  DepthViewMode mode = DepthViewMode::kSideBySide;
  double near_m = 1.0, far_m = 3.5;  // the ends of the colour map
};

// Width of the picture for a frame of width `width`.
inline int depth_view_width(int width, DepthViewMode mode) {
  return mode == DepthViewMode::kSideBySide ? 2 * width : width;
}

// Draws into `out` (CV_8UC3, RGB, frame height x depth_view_width; may wrap caller memory with a
// stride). Throws core::Error when sizes disagree.
void draw_depth_view(const core::RgbdFrame& frame, const DepthViewOptions& options, cv::Mat& out);

}  // namespace ti::stereo
