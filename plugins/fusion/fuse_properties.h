// The properties of tifuse that set the fusion itself (ti::fusion::FusionSettings: the merge
// voxel, the crop box, outlier removal) and their defaults, apart from the element that streams
// with them. Installed in this order (gst-inspect lists them so).
#pragma once

#include <gst/gst.h>

#include "fusion/fusion.h"
#include "param_flags.h"
#include "property_table.h"

namespace ti::plugin {

// tifuse's fusion settings before any property is set (a finer voxel than the library's).
inline ti::fusion::FusionSettings fuse_default_settings() {
  ti::fusion::FusionSettings s;
  s.voxel_m = 0.004;
  s.remove_outliers = false;
  s.outliers = {8, 2.0};
  return s;
}

// voxel-size, crop-box, outlier-removal, outlier-neighbours and outlier-stddev, stored in
// `impl.settings`. crop-box is installed with its getter alone ("rig" while impl.*crop_from_rig):
// the element parses the text in its own set_property, before it takes the lock. Returns
// crop-box's id.
template <class Impl>
guint install_fusion_properties(PropertyTable<Impl>& table, GObjectClass* klass,
                                bool Impl::*crop_from_rig) {
  using ti::fusion::FusionSettings;
  using ti::fusion::OutlierOptions;
  const FusionSettings defaults = fuse_default_settings();
  const auto playing = kPlaying;
  table.add(klass,
            g_param_spec_double("voxel-size", "Voxel size",
                                "Edge of the merge voxel in metres: the points of all clusters "
                                "in one voxel become one point (mean position and colour); 0 "
                                "keeps every point",
                                0.0, 1.0, defaults.voxel_m, playing),
            &FusionSettings::voxel_m);
  const guint crop_box = table.add(
      klass,
      g_param_spec_string("crop-box", "Crop box",
                          "Workspace box in the world frame, metres: "
                          "\"xmin,ymin,zmin,xmax,ymax,zmax\"; points outside it are dropped; "
                          "\"\" keeps everything; \"rig\": the workspace of the inputs' rig file, "
                          "which their caps carry (docs/rig-file.md), nothing cropped without one",
                          ti::fusion::kCropBoxRig, playing),
      typename PropertyTable<Impl>::Set(), [crop_from_rig](const Impl& impl, GValue* value) {
        const ti::fusion::CropSetting crop{impl.*crop_from_rig, impl.settings.crop};
        g_value_set_string(value, ti::fusion::format_crop_setting(crop).c_str());
      });
  table.add(klass,
            g_param_spec_boolean("outlier-removal", "Outlier removal",
                                 "Remove statistical outliers after the merge (PCL's "
                                 "StatisticalOutlierRemoval; costs several ms per frame)",
                                 defaults.remove_outliers, playing),
            &FusionSettings::remove_outliers);
  table.add(klass,
            g_param_spec_int("outlier-neighbours", "Outlier neighbours",
                             "Neighbours whose mean distance is compared (outlier-removal)", 1, 100,
                             defaults.outliers.neighbours, playing),
            &FusionSettings::outliers, &OutlierOptions::neighbours);
  table.add(klass,
            g_param_spec_double("outlier-stddev", "Outlier threshold",
                                "A point is an outlier when its mean neighbour distance exceeds "
                                "the cloud's mean by this many standard deviations "
                                "(outlier-removal)",
                                0.01, 100.0, defaults.outliers.stddev_mult, playing),
            &FusionSettings::outliers, &OutlierOptions::stddev_mult);
  return crop_box;
}

}  // namespace ti::plugin
