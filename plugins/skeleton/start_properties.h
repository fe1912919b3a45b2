// The "start" and "calibration-pose" properties of the elements that start a tracker themselves
// (tiskeltrack, and tiskelenc without an upstream tiskeltrack): one definition for both.
#pragma once

#include <gst/gst.h>

#include <string>

#include "param_flags.h"
#include "ti-enums.h"
#include "tiskeletonenums.h"

namespace ti::plugin {

// Installs both properties under `start_id` and `calibration_id`; `where` is how the start blurb
// begins ("Where the first pose comes from").
inline void install_start_properties(GObjectClass* klass, guint start_id, guint calibration_id,
                                     const char* where) {
  const std::string blurb =
      std::string(where) +
      ": auto (the skeleton and initial-pose files, else the first buffer's pose meta, else the "
      "performer's calibration pose), calibration-pose (the files, else the calibration pose; "
      "pose metas are not looked at: a real rig)";
  // GParamSpec keeps the blurb's pointer (static strings): give it one that lives on.
  g_object_class_install_property(
      klass, start_id,
      g_param_spec_enum("start", "Start", g_intern_string(blurb.c_str()), TI_TYPE_START_MODE,
                        TI_START_AUTO, kReadyOnly));
  g_object_class_install_property(
      klass, calibration_id,
      g_param_spec_enum("calibration-pose", "Calibration pose",
                        "The pose the performer starts in when the skeleton is measured from the "
                        "cloud: any (a T-pose or an A-pose), t-pose, a-pose (docs/tracking.md)",
                        TI_TYPE_CALIBRATION_POSE, TI_CALIBRATION_POSE_ANY, kReadyOnly));
}

}  // namespace ti::plugin
