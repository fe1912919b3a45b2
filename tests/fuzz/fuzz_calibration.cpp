// libFuzzer target for the calibration that travels in caps (lib/gst/calibration_string.h,
// lib/gst/caps.h): in distributed capture a cluster's caps, its four cameras' calibration strings
// and the workspace included, cross TCP as text and are parsed on the fusion machine. The first
// byte picks the parser, the rest is the text:
// - 0: one calibration string; an accepted camera must be formatted and read back equal, bit for
//   bit;
// - 1: a workspace field; an accepted box must be formatted and read back equal;
// - 2: whole caps (gst_caps_from_string, then parse_cluster_caps and parse_cloud_views); what is
//   accepted must come back equal through make_cluster_caps / set_cloud_views, caps to text and
//   text to caps, as it would cross the link again.
// Every parser must accept the text or throw core::Error.
// Seeds: tests/fuzz/corpus/fuzz_calibration (made by tests/fuzz/make_corpus.sh).
#include <gst/gst.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/error.h"
#include "gst/calibration_string.h"
#include "gst/caps.h"
#include "gst/media_types.h"

namespace {

void check(bool ok) {
  if (!ok)
    __builtin_trap();
}

// `caps` (taken) written as text and parsed again, as they cross a TCP link.
GstCaps* through_text(GstCaps* caps) {
  gchar* text = gst_caps_to_string(caps);
  gst_caps_unref(caps);
  GstCaps* back = gst_caps_from_string(text);
  g_free(text);
  check(back != nullptr);
  return back;
}

void calibration(const std::string& text) {
  ti::core::Camera camera;
  try {
    camera = ti::gst::parse_calibration(text);
  } catch (const ti::core::Error&) {
    return;
  }
  check(ti::gst::parse_calibration(ti::gst::format_calibration(camera)) == camera);
}

void workspace(const std::string& text) {
  ti::core::Workspace box;
  try {
    box = ti::gst::parse_workspace(text);
  } catch (const ti::core::Error&) {
    return;
  }
  check(ti::gst::parse_workspace(ti::gst::format_workspace(box)) == box);
}

void cluster_caps(const GstCaps* caps) {
  ti::gst::ClusterStreamInfo info;
  try {
    info = ti::gst::parse_cluster_caps(caps);
  } catch (const ti::core::Error&) {
    return;
  }
  GstCaps* again = through_text(ti::gst::make_cluster_caps(ti::gst::kRgbdRlezMediaType, info));
  const ti::gst::ClusterStreamInfo back = ti::gst::parse_cluster_caps(again);
  gst_caps_unref(again);
  check(back.width == info.width && back.height == info.height &&
        back.framerate == info.framerate && back.cluster == info.cluster &&
        back.workspace == info.workspace);
}

void cloud_views(const GstCaps* caps) {
  std::vector<ti::core::Camera> views;
  try {
    views = ti::gst::parse_cloud_views(caps);
  } catch (const ti::core::Error&) {
    return;
  }
  GstCaps* again = gst_caps_new_empty_simple(ti::gst::kCloudMediaType);
  ti::gst::set_cloud_views(again, views);
  again = through_text(again);
  check(ti::gst::parse_cloud_views(again) == views);
  gst_caps_unref(again);
}

}  // namespace

// GLib drops its first block of quarks when it grows the table (gst_init does), on purpose: a
// leak report at exit. Stacks through GLib, which has no frame pointers, end at g_malloc, so
// what GLib allocates is left out of the leak check; the parsers' own allocations stay in it.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libglib-2.0.so\n";
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  gst_init(nullptr, nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1)
    return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 3) {
    case 0:
      calibration(text);
      break;
    case 1:
      workspace(text);
      break;
    default: {
      if (text.find('\0') != std::string::npos)
        return 0;  // caps text is a C string
      GstCaps* caps = gst_caps_from_string(text.c_str());
      if (!caps)
        return 0;
      cluster_caps(caps);
      cloud_views(caps);
      gst_caps_unref(caps);
    }
  }
  return 0;
}
