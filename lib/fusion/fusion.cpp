#include "fusion.h"

#include <array>
#include <charconv>
#include <cmath>
#include <string>
#include <utility>

#include "core/cpu_time.h"
#include "core/error.h"
#include "core/number_list.h"

namespace ti::fusion {

void validate(const FusionSettings& s) {
  if (!(s.voxel_m >= 0) || !std::isfinite(s.voxel_m))
    throw core::Error("fusion: the voxel size must be 0 (no merge) or a positive number of metres");
  if (s.crop) {
    if (!s.crop->min_m.allFinite() || !s.crop->max_m.allFinite())
      throw core::Error("fusion: the crop box has a coordinate that is not a finite number");
    if (!(s.crop->min_m.array() < s.crop->max_m.array()).all())
      throw core::Error("fusion: the crop box's minimum must be below its maximum on every axis");
  }
  if (s.outliers.neighbours < 1)
    throw core::Error("fusion: outlier removal needs at least 1 neighbour");
  if (!(s.outliers.stddev_mult > 0) || !std::isfinite(s.outliers.stddev_mult))
    throw core::Error("fusion: the outlier threshold must be a positive number of deviations");
}

std::optional<CropBox> parse_crop_box(const std::string& text) {
  if (text.find_first_not_of(" \t") == std::string::npos)
    return std::nullopt;
  const std::vector<double> v = core::parse_number_list(
      text, 6, "crop box", "xmin,ymin,zmin,xmax,ymax,zmax in metres", 1e6, "1000 km");
  CropBox box{{float(v[0]), float(v[1]), float(v[2])}, {float(v[3]), float(v[4]), float(v[5])}};
  if (!(box.min_m.array() < box.max_m.array()).all())
    throw core::Error("crop box '" + text + "': each minimum must be below its maximum");
  return box;
}

std::string format_crop_box(const std::optional<CropBox>& box) {
  if (!box)
    return "";
  std::string s;
  const std::array<float, 6> v{box->min_m.x(), box->min_m.y(), box->min_m.z(),
                               box->max_m.x(), box->max_m.y(), box->max_m.z()};
  for (int i = 0; i < 6; ++i) {
    char buf[32];
    // The shortest text that reads back to the same float.
    const auto [last, ec] = std::to_chars(buf, buf + sizeof buf, v[i]);
    if (i)
      s += ',';
    s.append(buf, ec == std::errc() ? last : buf);
  }
  return s;
}

CropSetting parse_crop_setting(const std::string& text) {
  if (text == kCropBoxRig)
    return {true, std::nullopt};
  return {false, parse_crop_box(text)};
}

std::string format_crop_setting(const CropSetting& setting) {
  return setting.from_rig ? kCropBoxRig : format_crop_box(setting.box);
}

CropBox crop_box_of(const core::Workspace& workspace) {
  return {workspace.min_m.cast<float>(), workspace.max_m.cast<float>()};
}

FusionTotals& FusionTotals::operator+=(const FusionStats& frame) {
  frames++;
  clusters += frame.clusters;
  depth_pixels += frame.depth_pixels;
  cropped += frame.cropped;
  outliers += frame.outliers;
  points += frame.points;
  last_points = frame.points;
  cpu_ms += frame.back_projection_ms + frame.merge_ms + frame.outlier_ms;
  return *this;
}

Fuser::Fuser(FusionSettings settings) : settings_(std::move(settings)) {
  validate(settings_);
}

void Fuser::set_settings(FusionSettings settings) {
  validate(settings);
  settings_ = std::move(settings);
}

void Fuser::fuse(std::span<const ClusterView> views, core::PointCloud& out, FusionStats* stats) {
  FusionStats st;
  st.clusters = views.size();
  double t0 = core::thread_cpu_ms();
  core::PointCloud& all = settings_.voxel_m > 0 ? all_ : out;
  all.resize(0);  // first: set_has_cluster() would zero a label array of the old size
  all.set_has_cluster(true);
  for (const ClusterView& v : views) {
    if (!v.projection || !v.frame)
      throw core::Error("fusion: a cluster view without a frame or calibration");
    const BackProjectionCounts c = v.projection->append(*v.frame, v.cluster, settings_.crop, all);
    st.depth_pixels += c.depth_pixels;
    st.cropped += c.cropped;
  }
  double t1 = core::thread_cpu_ms();
  st.back_projection_ms = t1 - t0;
  if (settings_.voxel_m > 0)
    merger_.merge(all, settings_.voxel_m, out);
  st.merged = out.size();
  double t2 = core::thread_cpu_ms();
  st.merge_ms = t2 - t1;
  if (settings_.remove_outliers) {
    const std::vector<std::uint32_t> kept = statistical_inliers(out, settings_.outliers);
    st.outliers = out.size() - kept.size();
    keep_points(out, kept);
  }
  st.outlier_ms = core::thread_cpu_ms() - t2;
  st.points = out.size();
  if (stats)
    *stats = st;
}

}  // namespace ti::fusion
