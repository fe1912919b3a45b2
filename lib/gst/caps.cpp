#include "caps.h"

#include <algorithm>
#include <charconv>

#include "calibration_string.h"
#include "core/error.h"
#include "core/number_list.h"
#include "media_types.h"

namespace ti::gst {

namespace {

const GstStructure* single_structure(const GstCaps* caps) {
  if (!caps || gst_caps_get_size(caps) != 1)
    throw core::Error("caps: expected exactly one structure");
  if (!gst_caps_is_fixed(caps))
    throw core::Error("caps: not fixed");
  return gst_caps_get_structure(caps, 0);
}

int get_int(const GstStructure* s, const char* field) {
  int v = 0;
  if (!gst_structure_has_field(s, field))
    throw core::Error(std::string("caps field '") + field + "': missing");
  if (!gst_structure_get_int(s, field, &v))
    throw core::Error(std::string("caps field '") + field + "': expected an int");
  return v;
}

Framerate framerate_of(const GstStructure* s) {
  if (!gst_structure_has_field(s, "framerate"))
    return {};
  Framerate f;
  if (!gst_structure_get_fraction(s, "framerate", &f.num, &f.den) || f.den <= 0 || f.num < 0)
    throw core::Error("caps field 'framerate': expected a non-negative fraction");
  return f;
}

}  // namespace

std::string calibration_field(core::CameraRole role) {
  return std::string(kFieldCalibPrefix) + std::string(core::role_name(role));
}

GstCaps* make_cluster_caps(const char* media_type, const ClusterStreamInfo& info) {
  GstCaps* caps =
      gst_caps_new_simple(media_type, "width", G_TYPE_INT, info.width, "height", G_TYPE_INT,
                          info.height, "framerate", GST_TYPE_FRACTION, info.framerate.num,
                          info.framerate.den, kFieldCluster, G_TYPE_INT, info.cluster.id, nullptr);
  GstStructure* s = gst_caps_get_structure(caps, 0);
  for (core::CameraRole role : core::kCameraRoles) {
    const std::string text = format_calibration(info.cluster.camera(role));
    gst_structure_set(s, calibration_field(role).c_str(), G_TYPE_STRING, text.c_str(), nullptr);
  }
  if (info.workspace)
    gst_structure_set(s, kFieldWorkspace, G_TYPE_STRING, format_workspace(*info.workspace).c_str(),
                      nullptr);
  return caps;
}

std::string format_workspace(const core::Workspace& w) {
  // The shortest decimal that reads back to the same double, as for the calibration: with fewer
  // digits a box read from the rig file changes on its way, and a thin one reads back empty.
  std::string text;
  for (const double v :
       {w.min_m.x(), w.min_m.y(), w.min_m.z(), w.max_m.x(), w.max_m.y(), w.max_m.z()}) {
    char buf[32];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    text += (text.empty() ? "" : ",") + std::string(buf, end);
  }
  return text;
}

core::Workspace parse_workspace(const std::string& text) {
  const std::vector<double> v =
      core::parse_number_list(text, 6, "workspace", "xmin,ymin,zmin,xmax,ymax,zmax");
  core::Workspace w{Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5])};
  if (!(w.min_m.array() < w.max_m.array()).all())
    throw core::Error("workspace '" + text + "': min must be below max on every axis");
  return w;
}

ClusterStreamInfo parse_cluster_caps(const GstCaps* caps) {
  const GstStructure* s = single_structure(caps);
  ClusterStreamInfo info;
  info.width = get_int(s, "width");
  info.height = get_int(s, "height");
  if (info.width <= 0 || info.height <= 0)
    throw core::Error("caps: width and height must be positive");
  info.framerate = framerate_of(s);
  info.cluster.id = get_int(s, kFieldCluster);
  if (info.cluster.id < 0 || info.cluster.id > 255)
    throw core::Error("caps field 'cluster': out of range [0, 255]");
  for (core::CameraRole role : core::kCameraRoles) {
    const std::string field = calibration_field(role);
    const char* text = gst_structure_get_string(s, field.c_str());
    if (!text) {
      throw core::Error(
          "caps field '" + field +
          "': " + (gst_structure_has_field(s, field.c_str()) ? "expected a string" : "missing"));
    }
    try {
      core::Camera cam = parse_calibration(text);
      if (cam.width != info.width || cam.height != info.height)
        throw core::Error("calibrated for " + std::to_string(cam.width) + "x" +
                          std::to_string(cam.height) + " but the stream is " +
                          std::to_string(info.width) + "x" + std::to_string(info.height));
      info.cluster.camera(role) = cam;
    } catch (const core::Error& e) {
      throw core::Error("caps field '" + field + "': " + e.what());
    }
  }
  if (gst_structure_has_field(s, kFieldWorkspace)) {
    const char* text = gst_structure_get_string(s, kFieldWorkspace);
    if (!text)
      throw core::Error(std::string("caps field '") + kFieldWorkspace + "': expected a string");
    try {
      info.workspace = parse_workspace(text);
    } catch (const core::Error& e) {
      throw core::Error(std::string("caps field '") + kFieldWorkspace + "': " + e.what());
    }
  }
  return info;
}

GstCaps* cluster_caps_as(const GstCaps* caps, const char* media_type, GstCaps* filter) {
  GstCaps* out = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    GstStructure* s = gst_structure_copy(gst_caps_get_structure(caps, i));
    gst_structure_set_name(s, media_type);
    gst_caps_append_structure(out, s);
  }
  return filtered(out, filter);
}

GstCaps* filtered(GstCaps* caps, GstCaps* filter) {
  if (!filter)
    return caps;
  GstCaps* out = gst_caps_intersect_full(filter, caps, GST_CAPS_INTERSECT_FIRST);
  gst_caps_unref(caps);
  return out;
}

GstCaps* prefer_size(GstCaps* caps, int width, int height) {
  GstCaps* preferred = gst_caps_copy(caps);
  gst_caps_set_simple(preferred, "width", G_TYPE_INT, width, "height", G_TYPE_INT, height, nullptr);
  return gst_caps_merge(preferred, caps);
}

GstCaps* make_framed_caps(const char* media_type, Framerate framerate) {
  return gst_caps_new_simple(media_type, "framerate", GST_TYPE_FRACTION, framerate.num,
                             framerate.den, nullptr);
}

Framerate parse_framerate(const GstCaps* caps) {
  return framerate_of(single_structure(caps));
}

void set_cloud_views(GstCaps* caps, const std::vector<core::Camera>& views) {
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    GstStructure* s = gst_caps_get_structure(caps, i);
    if (views.empty()) {
      gst_structure_remove_field(s, "views");
      continue;
    }
    GValue array = G_VALUE_INIT;
    g_value_init(&array, GST_TYPE_ARRAY);
    for (const core::Camera& c : views) {
      GValue v = G_VALUE_INIT;
      g_value_init(&v, G_TYPE_STRING);
      g_value_set_string(&v, format_calibration(c).c_str());
      gst_value_array_append_and_take_value(&array, &v);
    }
    gst_structure_take_value(s, "views", &array);
  }
}

void set_cluster_views(GstCaps* caps, std::vector<core::Cluster> clusters) {
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const core::Cluster& a, const core::Cluster& b) { return a.id < b.id; });
  std::vector<core::Camera> views;
  for (const core::Cluster& c : clusters)
    views.push_back(c.camera(core::CameraRole::kReference));
  set_cloud_views(caps, views);
}

std::vector<core::Camera> parse_cloud_views(const GstCaps* caps) {
  const GstStructure* s = single_structure(caps);
  std::vector<core::Camera> views;
  const GValue* value = gst_structure_get_value(s, "views");
  if (!value)
    return views;
  if (!GST_VALUE_HOLDS_ARRAY(value))
    throw core::Error("caps field 'views' is not an array of calibration strings");
  for (guint i = 0; i < gst_value_array_get_size(value); ++i) {
    const GValue* v = gst_value_array_get_value(value, i);
    if (!G_VALUE_HOLDS_STRING(v) || !g_value_get_string(v))
      throw core::Error("caps field 'views', element " + std::to_string(i) + ": not a string");
    try {
      views.push_back(parse_calibration(g_value_get_string(v)));
    } catch (const core::Error& e) {
      throw core::Error("caps field 'views', element " + std::to_string(i) + ": " + e.what());
    }
  }
  return views;
}

}  // namespace ti::gst
