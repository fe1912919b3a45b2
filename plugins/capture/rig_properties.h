// The "rig" and "cluster" properties of the elements that read one cluster of a rig file
// (ticlustermux, tidragonflysrc): one definition for both; `rig_blurb` says what the element
// takes from the file.
#pragma once

#include <gst/gst.h>

#include <string>

#include "param_flags.h"
#include "property_table.h"

namespace ti::plugin {

template <class Impl, class Settings>
void install_rig_properties(PropertyTable<Impl>& table, GObjectClass* klass, const char* rig_blurb,
                            std::string Settings::*rig, int Settings::*cluster,
                            int default_cluster) {
  table.add(klass, g_param_spec_string("rig", "Rig file", rig_blurb, nullptr, kReadyOnly), rig);
  table.add(klass,
            g_param_spec_int("cluster", "Cluster", "Id of the cluster in the rig file", 0, 255,
                             default_cluster, kReadyOnly),
            cluster);
}

}  // namespace ti::plugin
