#include "depth_view.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"

namespace ti::stereo {

void draw_depth_view(const core::RgbdFrame& frame, const DepthViewOptions& options, cv::Mat& out) {
  frame.validate();
  const int w = frame.width(), h = frame.height();
  const int ow = depth_view_width(w, options.mode);
  if (out.type() != CV_8UC3 || out.cols != ow || out.rows != h)
    throw core::Error("depth view: the picture must be " + std::to_string(ow) + "x" +
                      std::to_string(h) + " RGB");
  if (!(options.far_m > options.near_m && options.near_m >= 0))
    throw core::Error("depth view: need 0 <= near < far");
  const bool depth = options.mode != DepthViewMode::kColour;
  const bool colour = options.mode != DepthViewMode::kDepth;
  if (depth) {
    // 255 at near, 0 at far, then the turbo colour map (red near, blue far).
    cv::Mat level(h, w, CV_8U);
    const double near_mm = options.near_m * 1000, span = (options.far_m - options.near_m) * 1000;
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* d = frame.depth_mm.ptr<std::uint16_t>(y);
      std::uint8_t* l = level.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x)
        l[x] = std::uint8_t(std::clamp(255.0 * (1.0 - (d[x] - near_mm) / span), 0.0, 255.0));
    }
    cv::Mat bgr, rgb;
    cv::applyColorMap(level, bgr, cv::COLORMAP_TURBO);
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    rgb.setTo(cv::Scalar::all(0), frame.depth_mm == 0);
    rgb.copyTo(out.colRange(0, w));
  }
  if (colour)
    frame.colour.copyTo(out.colRange(depth ? w : 0, depth ? 2 * w : w));
}

}  // namespace ti::stereo
