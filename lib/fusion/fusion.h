// Fusion of the clusters' depth maps into one point cloud, as the fusion machine of the original
// system did: back-project every cluster's depth with its calibration (back_projection.h), keep
// what lies in the workspace box, merge where clusters overlap (voxel_merge.h), and optionally
// remove statistical outliers (outliers.h). Every output point carries the index of the cluster
// that saw it.
//
// Thread-safety: one Fuser per thread (scratch buffers); settings are fixed per call.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "back_projection.h"
#include "core/point_cloud.h"
#include "core/rgbd_frame.h"
#include "core/rig.h"
#include "outliers.h"
#include "voxel_merge.h"

namespace ti::fusion {

struct FusionSettings {
  double voxel_m = 0.005;        // edge of the merge voxel; 0 keeps every point
  std::optional<CropBox> crop;   // nullopt keeps points anywhere
  bool remove_outliers = false;  // statistical outlier removal after the merge
  OutlierOptions outliers;
  friend bool operator==(const FusionSettings&, const FusionSettings&) = default;
};

// One cluster's frame. The pointers must stay valid during fuse().
struct ClusterView {
  const BackProjection* projection = nullptr;
  const core::RgbdFrame* frame = nullptr;
  std::uint8_t cluster = 0;
};

struct FusionStats {
  std::size_t clusters = 0;
  std::size_t depth_pixels = 0;  // pixels with depth, all clusters
  std::size_t cropped = 0;       // of which outside the crop box
  std::size_t merged = 0;        // points after the merge
  std::size_t outliers = 0;      // removed as outliers
  std::size_t points = 0;        // output
  // CPU time of the calling thread per stage, milliseconds.
  double back_projection_ms = 0, merge_ms = 0, outlier_ms = 0;
};

// FusionStats summed over frames (an element's statistics since its start).
struct FusionTotals {
  std::uint64_t frames = 0;
  std::uint64_t clusters = 0, depth_pixels = 0, cropped = 0, outliers = 0, points = 0;
  std::uint64_t last_points = 0;  // of the last frame
  double cpu_ms = 0;              // all stages
  FusionTotals& operator+=(const FusionStats& frame);
  // `total` per frame (the total itself before the first frame).
  double mean(double total) const { return total / (frames ? double(frames) : 1.0); }
};

// Throws core::Error naming the problem when settings are unusable (negative voxel, an empty or
// inverted crop box, bad outlier options).
void validate(const FusionSettings& settings);

// A crop box as text: six numbers "xmin,ymin,zmin,xmax,ymax,zmax" in metres (spaces allowed);
// "" is no box. Throws core::Error naming what is wrong.
std::optional<CropBox> parse_crop_box(const std::string& text);
// The inverse ("" for nullopt); numbers read back exactly.
std::string format_crop_box(const std::optional<CropBox>& box);

// The crop box as it is set: a box (or none), or kCropBoxRig, the workspace of the rig the
// clusters come from, known only once their calibration arrives.
inline constexpr const char* kCropBoxRig = "rig";
struct CropSetting {
  bool from_rig = false;
  std::optional<CropBox> box;  // without from_rig
};
// kCropBoxRig, or parse_crop_box's text (and its errors).
CropSetting parse_crop_setting(const std::string& text);
// The inverse.
std::string format_crop_setting(const CropSetting& setting);
// A rig's workspace as a crop box.
CropBox crop_box_of(const core::Workspace& workspace);

class Fuser {
 public:
  // Throws core::Error for unusable settings (validate()).
  explicit Fuser(FusionSettings settings = {});
  const FusionSettings& settings() const { return settings_; }
  // Throws core::Error for unusable settings and keeps the old ones.
  void set_settings(FusionSettings settings);

  // Replaces `out` with the fused cloud (with a cluster array). Throws core::Error when a view
  // is incomplete or a frame's size does not match its calibration.
  void fuse(std::span<const ClusterView> views, core::PointCloud& out,
            FusionStats* stats = nullptr);

 private:
  FusionSettings settings_;
  core::PointCloud all_;
  VoxelMerger merger_;
};

}  // namespace ti::fusion
