// Background subtraction for one monochrome camera: a running Gaussian average per pixel.
//
// Each pixel keeps a mean and a variance of its grey level. A pixel is foreground when it
// differs from the mean by more than `threshold` standard deviations (the deviation is never
// taken below `min_sigma`, so a noise-free plate does not make every flicker foreground).
//
// Learning: the first `learn_frames` frames update every pixel (a plain average and variance of
// those frames, the background plate); after that, in adaptive mode, only background pixels
// update, with weight `learning_rate`, so the model follows slow light changes without learning
// a person who stands still. In plate mode the model stays as learnt. While learning, no pixel
// is foreground.
//
// The foreground mask is cleaned with a morphological opening (isolated noise pixels) and
// closing (small holes).
//
// Thread-safety: not reentrant per instance; instances are independent.
#pragma once

#include <opencv2/core.hpp>

namespace ti::stereo {

enum class BackgroundMode {
  kAdaptive,  // learn, then follow the background pixels
  kPlate,     // learn, then keep
  kNone,      // no subtraction: every valid pixel is foreground
};

struct BackgroundOptions {
  BackgroundMode mode = BackgroundMode::kAdaptive;
  int learn_frames = 10;
  double learning_rate = 0.02;  // weight of a new frame for background pixels, adaptive mode
  double threshold = 3.0;       // in standard deviations
  double min_sigma = 2.0;       // grey levels
};

class BackgroundModel {
 public:
  explicit BackgroundModel(BackgroundOptions options = {}) : options_(options) {}

  const BackgroundOptions& options() const { return options_; }
  // Changes threshold and learning rate without losing what was learnt; a new mode or learning
  // length restarts learning.
  void set_options(const BackgroundOptions& options);

  // Forgets the model: the next learn_frames frames are the background plate.
  void restart();
  bool learning() const { return options_.mode != BackgroundMode::kNone && learnt_ < learn(); }
  int frames_learnt() const { return learnt_; }

  // Updates the model with `gray` (CV_8U; a new size restarts learning) and writes the
  // foreground mask (CV_8U, 255 = foreground). `valid` (CV_8U, or empty for all) marks the
  // pixels that see anything; invalid pixels are never foreground.
  void apply(const cv::Mat& gray, const cv::Mat& valid, cv::Mat& foreground);

 private:
  int learn() const { return options_.learn_frames < 1 ? 1 : options_.learn_frames; }

  BackgroundOptions options_;
  cv::Mat mean_, var_;  // CV_32F
  int learnt_ = 0;
  cv::Mat raw_, scratch_;
};

}  // namespace ti::stereo
