// Accuracy of a depth map against ground truth, in the terms the project's targets use.
//
// Foreground = pixels where the truth has depth (> 0). Coverage is the share of them that got a
// depth; errors are relative, |depth - truth| / truth, over the covered ones. Depth where the
// truth has none (the background) is counted apart as false depth.
//
// Thread-safety: pure function.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ti::stereo {

struct DepthAccuracy {
  int foreground = 0;           // truth pixels
  int covered = 0;              // of which with depth
  int false_depth = 0;          // depth where the truth has none
  double coverage = 0;          // covered / foreground
  double median_rel_error = 0;  // median |d - t| / t over covered pixels
  double p95_rel_error = 0;     // 95th percentile
  double wrong_10_percent = 0;  // share of covered pixels off by more than 10 %
  double false_depth_rate = 0;  // false_depth / (pixels without truth)

  std::string summary() const;  // one line, e.g. "coverage 91.2 %, median 1.1 %, ..."
};

// depth_mm and truth_mm: CV_16U of the same size. Pixels where `ignore` (CV_8U, optional) is
// non-zero are left out.
DepthAccuracy depth_accuracy(const cv::Mat& depth_mm, const cv::Mat& truth_mm,
                             const cv::Mat& ignore = cv::Mat());

// Pools several frames: concatenates their per-pixel errors (so medians are of all pixels).
class DepthAccuracyPool {
 public:
  void add(const cv::Mat& depth_mm, const cv::Mat& truth_mm, const cv::Mat& ignore = cv::Mat());
  DepthAccuracy result() const;

 private:
  std::vector<float> errors_;
  long foreground_ = 0, false_depth_ = 0, background_ = 0;
};

}  // namespace ti::stereo
