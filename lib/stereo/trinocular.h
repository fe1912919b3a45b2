// Depth and registered colour for one camera cluster, as each cluster computer of the original
// system made them: undistort and rectify the triplet, subtract the background, match the three
// images, triangulate, and colour the points from the colour camera.
//
// Output (core::RgbdFrame) is on the reference camera's own pixel grid (with its distortion), so
// a consumer back-projects it with the reference camera's calibration alone: depth in mm along
// the reference camera's z, 0 where there is no depth; colour sampled (bilinear) from the colour
// camera where the point is visible to it, black where there is no depth.
//
// Colour visibility: the points are drawn into the colour camera with a depth buffer; a point
// more than `colour_occlusion_m` behind the nearest point seen by that colour pixel is hidden
// from the colour camera (an arm in front of the body, seen from 6 cm to the side) and takes the
// colour of its nearest visible neighbour on the reference row instead of the occluder's.
//
// Thread-safety: process() is not reentrant per instance; instances are independent.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "background.h"
#include "core/rgbd_frame.h"
#include "core/rig.h"
#include "matcher.h"
#include "rectification.h"

namespace ti::stereo {

struct TrinocularOptions {
  BackgroundOptions background;
  MatcherOptions matcher;
  double colour_occlusion_m = 0.03;
};

struct TrinocularStats {
  MatchStats match;
  bool learning = false;  // the frame went into the background plate (no depth)
  int depth_pixels = 0;   // reference pixels with depth in the output
  int colour_hidden = 0;  // of which hidden from the colour camera
  // Time per stage, milliseconds of this thread's CPU time.
  double rectify_ms = 0, background_ms = 0, match_ms = 0, output_ms = 0;
};

class TrinocularDepth {
 public:
  // Throws core::Error when the cluster's triplet cannot be rectified or the options are bad.
  TrinocularDepth(const core::Cluster& cluster, const TrinocularOptions& options = {});

  const core::Cluster& cluster() const { return cluster_; }
  const RectifiedGeometry& geometry() const { return geometry_; }
  const TrinocularOptions& options() const { return options_; }
  int hypotheses() const { return matcher_.hypotheses(); }

  // Background options can change between frames (set_options keeps what was learnt unless the
  // mode or learning length change).
  void set_background_options(const BackgroundOptions& options);
  // Learn the background again from the next frames (take a new plate).
  void restart_background();

  // gray: reference, second, third (CV_8U, calibrated sizes); colour: CV_8UC3 RGB. `out` is
  // written in place when its images already have the reference camera's size and the right
  // types (e.g. wrapping an output buffer), else allocated. Throws core::Error on a size or type
  // mismatch of the inputs.
  TrinocularStats process(const std::array<cv::Mat, kTripletSize>& gray, const cv::Mat& colour,
                          core::RgbdFrame& out);

  // Intermediate images of the last frame, for inspection and tests (rectified grid).
  const std::array<cv::Mat, kTripletSize>& rectified() const { return rectified_; }
  const std::array<cv::Mat, kTripletSize>& foreground() const { return foreground_; }
  const cv::Mat& rectified_inverse_depth() const { return inverse_depth_; }

 private:
  void make_output(const cv::Mat& colour, core::RgbdFrame& out, TrinocularStats& stats);

  core::Cluster cluster_;
  TrinocularOptions options_;
  RectifiedGeometry geometry_;
  RectificationMaps maps_;
  TrinocularMatcher matcher_;
  std::array<BackgroundModel, kTripletSize> background_;
  std::array<cv::Mat, kTripletSize> rectified_, foreground_;
  cv::Mat inverse_depth_;
  cv::Mat reference_rays_;  // CV_32FC2: undistorted normalised ray of each reference pixel
  cv::Mat colour_depth_;    // CV_32F z-buffer in the colour camera
  cv::Mat projected_;       // CV_32FC3 scratch: colour camera pixel and depth per point
  std::vector<char> hidden_;
};

}  // namespace ti::stereo
