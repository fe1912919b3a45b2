// A board capture on disk and the board views found in it.
//
// A capture folder holds one PNG file per camera and frame, named
// cluster-<id>-<role>-<frame>.png (for example cluster-3-colour-000120.png; role is reference,
// second, third or colour; frames with the same number were taken at the same instant, as a
// triggered rig takes them). Grey images for the monochrome cameras, RGB for the colour one;
// pipelines/board-capture.sh writes such a folder from the studio, and a real rig's capture
// program can write the same.
//
// Thread-safety: ViewCollector::add may be called from several threads at once.
#pragma once

#include <filesystem>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/chess_board.h"
#include "core/rig.h"
#include "rig_calibration.h"

namespace ti::calibration {

std::string capture_file_name(int cluster, core::CameraRole role, int frame);

struct CaptureImage {
  int cluster = 0;
  core::CameraRole role = core::CameraRole::kReference;
  int frame = 0;
  std::filesystem::path path;
};

// The capture's images, sorted by frame, cluster and role. Other files are ignored; a file that
// starts with "cluster-" and ends with ".png" but does not follow the pattern is an error, as is
// a folder without any capture image.
std::vector<CaptureImage> list_capture(const std::filesystem::path& folder);

// Finds the board in images and keeps the views per camera.
class ViewCollector {
 public:
  explicit ViewCollector(core::ChessBoard board) : board_(board) {}

  // Looks for the board in `image` (CV_8UC1 or CV_8UC3 RGB); true when it was found. Throws
  // core::Error when the camera's image size changes during the capture.
  bool add(int cluster, core::CameraRole role, int frame, const cv::Mat& image);

  std::vector<CameraViews> views() const;  // sorted by cluster and role
  long images() const;

 private:
  core::ChessBoard board_;
  mutable std::mutex mutex_;
  std::map<std::pair<int, int>, CameraViews> cameras_;  // (cluster, role)
  long images_ = 0;
};

}  // namespace ti::calibration
