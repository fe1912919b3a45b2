// The Middlebury "Tsukuba" images (../shared/data/stereo/tsukuba) as a camera cluster: five
// views on a horizontal line, equally spaced, parallel, no distortion. The ground truth is the
// disparity between neighbouring views for the centre view (col3), scaled by 16 in the PGM.
//
// The calibration is what the images imply up to scale: focal length and baseline only meet as
// f * B = disparity * depth, so any pair that keeps f * B gives the same disparities. Here
// f = 600 px and B = 0.1 m, so depth_m = 60 / disparity_px.
#pragma once

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/rig.h"
#include "shared_data.h"

namespace ti::test {

inline constexpr double kTsukubaFocalPx = 600;
inline constexpr double kTsukubaBaselineM = 0.1;
inline constexpr int kTsukubaBorder = 18;  // the border Middlebury's evaluation leaves out

inline std::filesystem::path tsukuba_dir() {
  return shared_data("stereo/tsukuba");
}

inline std::filesystem::path tsukuba_view(int column) {
  return tsukuba_dir() / ("scene1.row3.col" + std::to_string(column) + ".ppm");
}

// A camera of the line at column `column` (1..5); the centre column 3 is at x = 0.
inline core::Camera tsukuba_camera(int column, int width = 384, int height = 288) {
  core::Camera c;
  c.width = width;
  c.height = height;
  c.intrinsics = {kTsukubaFocalPx, kTsukubaFocalPx, (width - 1) / 2.0, (height - 1) / 2.0};
  c.extrinsics.translation_m = Eigen::Vector3d((column - 3) * kTsukubaBaselineM, 0, 0);
  return c;
}

// Reference col3, second `second` (right of it, e.g. 4 or 5), third `third` (left, 2 or 1); the
// colour camera is the reference's own view.
inline core::Cluster tsukuba_cluster(int second, int third, int id = 0) {
  core::Cluster cl;
  cl.id = id;
  cl.camera(core::CameraRole::kReference) = tsukuba_camera(3);
  cl.camera(core::CameraRole::kSecond) = tsukuba_camera(second);
  cl.camera(core::CameraRole::kThird) = tsukuba_camera(third);
  cl.camera(core::CameraRole::kColour) = tsukuba_camera(3);
  return cl;
}

inline cv::Mat read_gray(const std::filesystem::path& p) {
  return cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
}

inline cv::Mat read_rgb(const std::filesystem::path& p) {
  cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_COLOR), rgb;
  if (!bgr.empty())
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

// Share of known (truth > 0), non-border pixels whose disparity is off by more than 1 pixel or
// missing, for a depth map (mm) of the centre view.
struct DisparityScore {
  int known = 0, bad = 0, missing = 0;
  double bad_rate() const { return known ? double(bad) / known : 1.0; }
};

inline DisparityScore score_tsukuba(const cv::Mat& depth_mm, const cv::Mat& truth16) {
  DisparityScore s;
  for (int y = kTsukubaBorder; y < truth16.rows - kTsukubaBorder; ++y)
    for (int x = kTsukubaBorder; x < truth16.cols - kTsukubaBorder; ++x) {
      const int t = truth16.at<std::uint8_t>(y, x);
      if (!t)
        continue;
      ++s.known;
      const int mm = depth_mm.at<std::uint16_t>(y, x);
      if (!mm) {
        ++s.missing;
        ++s.bad;
        continue;
      }
      const double d = kTsukubaFocalPx * kTsukubaBaselineM / (mm * 1e-3);
      if (std::abs(d - t / 16.0) > 1.0)
        ++s.bad;
    }
  return s;
}

}  // namespace ti::test
