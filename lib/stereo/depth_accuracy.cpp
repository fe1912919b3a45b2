#include "depth_accuracy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace ti::stereo {

std::string DepthAccuracy::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "coverage %.1f %% of %d px, median error %.2f %%, 95th %.2f %%, off by >10 %%: "
                "%.2f %%, false depth %.2f %% of background",
                100 * coverage, foreground, 100 * median_rel_error, 100 * p95_rel_error,
                100 * wrong_10_percent, 100 * false_depth_rate);
  return buf;
}

void DepthAccuracyPool::add(const cv::Mat& depth_mm, const cv::Mat& truth_mm,
                            const cv::Mat& ignore) {
  CV_Assert(depth_mm.type() == CV_16U && truth_mm.type() == CV_16U &&
            depth_mm.size() == truth_mm.size());
  CV_Assert(ignore.empty() || (ignore.type() == CV_8U && ignore.size() == depth_mm.size()));
  for (int y = 0; y < depth_mm.rows; ++y) {
    const std::uint16_t* d = depth_mm.ptr<std::uint16_t>(y);
    const std::uint16_t* t = truth_mm.ptr<std::uint16_t>(y);
    const std::uint8_t* ig = ignore.empty() ? nullptr : ignore.ptr<std::uint8_t>(y);
    for (int x = 0; x < depth_mm.cols; ++x) {
      if (ig && ig[x])
        continue;
      if (!t[x]) {
        ++background_;
        false_depth_ += d[x] != 0;
        continue;
      }
      ++foreground_;
      if (d[x])
        errors_.push_back(std::abs(float(d[x]) - float(t[x])) / float(t[x]));
    }
  }
}

DepthAccuracy DepthAccuracyPool::result() const {
  DepthAccuracy a;
  a.foreground = int(foreground_);
  a.covered = int(errors_.size());
  a.false_depth = int(false_depth_);
  a.coverage = foreground_ ? double(errors_.size()) / double(foreground_) : 0;
  a.false_depth_rate = background_ ? double(false_depth_) / double(background_) : 0;
  if (!errors_.empty()) {
    std::vector<float> e = errors_;
    auto at = [&e](double q) {
      const std::size_t k = std::min(e.size() - 1, std::size_t(q * double(e.size())));
      std::nth_element(e.begin(), e.begin() + long(k), e.end());
      return double(e[k]);
    };
    a.median_rel_error = at(0.5);
    a.p95_rel_error = at(0.95);
    a.wrong_10_percent =
        double(std::count_if(e.begin(), e.end(), [](float v) { return v > 0.1f; })) /
        double(e.size());
  }
  return a;
}

DepthAccuracy depth_accuracy(const cv::Mat& depth_mm, const cv::Mat& truth_mm,
                             const cv::Mat& ignore) {
  DepthAccuracyPool pool;
  pool.add(depth_mm, truth_mm, ignore);
  return pool.result();
}

}  // namespace ti::stereo
