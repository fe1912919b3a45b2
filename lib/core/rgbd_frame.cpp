#include "rgbd_frame.h"

#include <string>

#include "error.h"

namespace ti::core {

RgbdFrame::RgbdFrame(int width, int height)
    : depth_mm(height, width, CV_16UC1, cv::Scalar(0)),
      colour(height, width, CV_8UC3, cv::Scalar(0, 0, 0)) {}

int RgbdFrame::valid_pixels() const {
  return depth_mm.empty() ? 0 : cv::countNonZero(depth_mm);
}

void RgbdFrame::validate() const {
  if (depth_mm.type() != CV_16UC1)
    throw Error("rgbd frame: depth must be CV_16UC1 (millimetres), got type " +
                std::to_string(depth_mm.type()));
  if (colour.type() != CV_8UC3)
    throw Error("rgbd frame: colour must be CV_8UC3 (RGB), got type " +
                std::to_string(colour.type()));
  if (depth_mm.size() != colour.size())
    throw Error("rgbd frame: depth is " + std::to_string(depth_mm.cols) + "x" +
                std::to_string(depth_mm.rows) + " but colour is " + std::to_string(colour.cols) +
                "x" + std::to_string(colour.rows));
}

}  // namespace ti::core
