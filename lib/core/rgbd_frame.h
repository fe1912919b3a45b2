// One depth + colour image pair registered to a cluster's reference camera.
//
// depth_mm is CV_16UC1 in millimetres along the reference camera's optical axis, 0 = no data;
// colour is CV_8UC3 in R, G, B byte order (not OpenCV's usual BGR). Both are width x height.
//
// Thread-safety: a value type; cv::Mat members share pixel data on copy (use clone() to detach).
#pragma once

#include <opencv2/core.hpp>

namespace ti::core {

struct RgbdFrame {
  cv::Mat depth_mm;  // CV_16UC1
  cv::Mat colour;    // CV_8UC3, RGB

  RgbdFrame() = default;
  // Zero depth (no data) and black colour of the given size.
  RgbdFrame(int width, int height);

  int width() const { return depth_mm.cols; }
  int height() const { return depth_mm.rows; }
  // Number of pixels with depth.
  int valid_pixels() const;
  // Throws Error when types or sizes disagree.
  void validate() const;
};

}  // namespace ti::core
