// The "start" and "calibration-pose" properties of the elements that start a tracker themselves
// (tiskeltrack, and tiskelenc without an upstream tiskeltrack), and the reading of their
// skeleton and initial-pose files at start: one definition for both.
#pragma once

#include <gst/gst.h>

#include <exception>
#include <string>

#include "gst/skeleton_source.h"
#include "param_flags.h"
#include "property_table.h"
#include "ti-enums.h"
#include "tiskeletonenums.h"

namespace ti::plugin {

// Installs both properties in `table`, stored in `start` and `calibration` of the element's
// settings; `where` is how the start blurb begins ("Where the first pose comes from").
template <class Impl, class Settings>
void install_start_properties(PropertyTable<Impl>& table, GObjectClass* klass,
                              TiStartMode Settings::*start,
                              TiCalibrationPose Settings::*calibration, const char* where) {
  const std::string blurb =
      std::string(where) +
      ": auto (the skeleton and initial-pose files, else the first buffer's pose meta, else the "
      "performer's calibration pose), calibration-pose (the files, else the calibration pose; "
      "pose metas are not looked at: a real rig)";
  // GParamSpec keeps the blurb's pointer (static strings): give it one that lives on.
  table.add(klass,
            g_param_spec_enum("start", "Start", g_intern_string(blurb.c_str()), TI_TYPE_START_MODE,
                              TI_START_AUTO, kReadyOnly),
            start);
  table.add(klass,
            g_param_spec_enum("calibration-pose", "Calibration pose",
                              "The pose the performer starts in when the skeleton is measured "
                              "from the cloud: any (a T-pose or an A-pose), t-pose, a-pose "
                              "(docs/tracking.md)",
                              TI_TYPE_CALIBRATION_POSE, TI_CALIBRATION_POSE_ANY, kReadyOnly),
            calibration);
}

// Reads the skeleton and initial-pose files (either may be empty) into `files`; posts a
// RESOURCE READ error naming the problem and returns false when one cannot be used.
inline bool load_start_files(GstElement* element, const std::string& skeleton_path,
                             const std::string& pose_path, ti::gst::SkeletonFiles& files) {
  try {
    files = ti::gst::load_skeleton_files(skeleton_path, pose_path);
    return true;
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(element, RESOURCE, READ, ("%s", e.what()), (nullptr));
    return false;
  }
}

}  // namespace ti::plugin
