#include "board_capture.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <tuple>

#include "board_detection.h"
#include "core/error.h"

namespace ti::calibration {

std::string capture_file_name(int cluster, core::CameraRole role, int frame) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "cluster-%d-%s-%06d.png", cluster,
                std::string(core::role_name(role)).c_str(), frame);
  return buf;
}

namespace {

bool parse_int(std::string_view s, int& out) {
  if (s.empty() || s.size() > 9)
    return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && out >= 0;
}

}  // namespace

std::vector<CaptureImage> list_capture(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    throw core::Error(folder.string() + ": not a folder");
  std::vector<CaptureImage> out;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with("cluster-") || !name.ends_with(".png"))
      continue;
    const std::string_view stem = std::string_view(name).substr(8, name.size() - 12);
    const std::size_t a = stem.find('-'), b = stem.rfind('-');
    CaptureImage img;
    std::optional<core::CameraRole> role;
    if (a == std::string_view::npos || b == a || !parse_int(stem.substr(0, a), img.cluster) ||
        !(role = core::role_from_name(stem.substr(a + 1, b - a - 1))) ||
        !parse_int(stem.substr(b + 1), img.frame))
      throw core::Error(entry.path().string() +
                        ": not a capture image name (cluster-<id>-<role>-<frame>.png, role "
                        "reference, second, third or colour)");
    img.role = *role;
    img.path = entry.path();
    out.push_back(std::move(img));
  }
  if (out.empty())
    throw core::Error(folder.string() +
                      ": no capture images (cluster-<id>-<role>-<frame>.png) in it");
  std::sort(out.begin(), out.end(), [](const CaptureImage& x, const CaptureImage& y) {
    return std::make_tuple(x.frame, x.cluster, int(x.role)) <
           std::make_tuple(y.frame, y.cluster, int(y.role));
  });
  return out;
}

bool ViewCollector::add(int cluster, core::CameraRole role, int frame, const cv::Mat& image) {
  const auto corners = detect_chess_board(image, board_);
  std::lock_guard lock(mutex_);
  ++images_;
  CameraViews& c = cameras_[{cluster, int(role)}];
  if (c.width == 0) {
    c.cluster = cluster;
    c.role = role;
    c.width = image.cols;
    c.height = image.rows;
  } else if (c.width != image.cols || c.height != image.rows) {
    throw core::Error(camera_name(cluster, role) + ", frame " + std::to_string(frame) + ": " +
                      std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                      " image, earlier ones were " + std::to_string(c.width) + "x" +
                      std::to_string(c.height));
  }
  if (!corners)
    return false;
  c.views[frame] = *corners;
  return true;
}

std::vector<CameraViews> ViewCollector::views() const {
  std::lock_guard lock(mutex_);
  std::vector<CameraViews> out;
  for (const auto& [key, c] : cameras_)
    out.push_back(c);
  return out;
}

long ViewCollector::images() const {
  std::lock_guard lock(mutex_);
  return images_;
}

}  // namespace ti::calibration
