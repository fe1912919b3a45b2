#include "background.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace ti::stereo {

void BackgroundModel::set_options(const BackgroundOptions& options) {
  const bool relearn =
      options.mode != options_.mode || options.learn_frames != options_.learn_frames;
  options_ = options;
  if (relearn)
    restart();
}

void BackgroundModel::restart() {
  learnt_ = 0;
  mean_.release();
  var_.release();
}

void BackgroundModel::apply(const cv::Mat& gray, const cv::Mat& valid, cv::Mat& foreground) {
  CV_Assert(gray.type() == CV_8U);
  foreground.create(gray.size(), CV_8U);
  if (options_.mode == BackgroundMode::kNone) {
    if (valid.empty())
      foreground.setTo(255);
    else
      valid.copyTo(foreground);
    return;
  }
  if (mean_.size() != gray.size())
    restart();
  if (mean_.empty()) {
    mean_ = cv::Mat::zeros(gray.size(), CV_32F);
    var_ = cv::Mat::zeros(gray.size(), CV_32F);
  }

  const int n = gray.rows * gray.cols;
  const std::uint8_t* g = gray.ptr<std::uint8_t>();
  float* mean = mean_.ptr<float>();
  float* var = var_.ptr<float>();
  if (learnt_ < learn()) {
    // Welford's running mean and variance of the plate frames.
    const float k = 1.0f / float(learnt_ + 1);
    for (int i = 0; i < n; ++i) {
      const float x = g[i];
      const float d = x - mean[i];
      mean[i] += d * k;
      var[i] += (d * (x - mean[i]) - var[i]) * k;
    }
    ++learnt_;
    foreground.setTo(0);
    return;
  }

  raw_.create(gray.size(), CV_8U);
  std::uint8_t* fg = raw_.ptr<std::uint8_t>();
  const float t2 = float(options_.threshold * options_.threshold);
  const float min_var = float(options_.min_sigma * options_.min_sigma);
  for (int i = 0; i < n; ++i) {
    const float d = float(g[i]) - mean[i];
    fg[i] = d * d > t2 * std::max(var[i], min_var) ? 255 : 0;
  }
  if (!valid.empty())
    cv::bitwise_and(raw_, valid, raw_);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
  cv::morphologyEx(raw_, scratch_, cv::MORPH_OPEN, kernel);
  cv::morphologyEx(scratch_, foreground, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  if (!valid.empty())
    cv::bitwise_and(foreground, valid, foreground);

  if (options_.mode == BackgroundMode::kAdaptive && options_.learning_rate > 0) {
    const float a = float(std::min(1.0, options_.learning_rate));
    for (int i = 0; i < n; ++i) {
      if (fg[i])  // the raw mask: only pixels that look like background learn
        continue;
      const float d = float(g[i]) - mean[i];
      mean[i] += a * d;
      var[i] += a * (d * d - var[i]);
    }
  }
}

}  // namespace ti::stereo
