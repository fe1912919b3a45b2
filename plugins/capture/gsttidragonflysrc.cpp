/**
 * SECTION:element-tidragonflysrc
 * @title: tidragonflysrc
 *
 * A real camera cluster of four Point Grey Dragonfly cameras, or any IIDC (IEEE 1394) cameras.
 *
 * The cluster is cluster #tidragonflysrc:cluster of the rig file #tidragonflysrc:rig, which gives
 * each camera's GUID, the trigger and the calibration. The element is a bin:
 *
 * - for each camera a `dc1394src` (named `src_reference`, `src_second`, `src_third`,
 *   `src_colour`) whose `guid` is the camera's GUID from the rig, asked for
 *   #tidragonflysrc:capture-width x #tidragonflysrc:capture-height at #tidragonflysrc:framerate
 *   (`capture_<role>` capsfilters): GRAY8 for the monochrome cameras, raw Bayer for the colour
 *   camera, which goes through `bayer2rgb` (#tidragonflysrc:bayer-pattern);
 * - `videoscale` and `videoconvert` to the size each camera is calibrated for in the rig,
 *   GRAY8 or RGB (`size_<role>` capsfilters);
 * - a `ticlustermux` (`mux`) that matches the four streams by time and puts the calibration in
 *   the caps; its source pad is the bin's `src` (`video/x-ti-cluster`).
 *
 * The children are made when the element goes from NULL to READY (again whenever a property
 * changed), without touching any hardware, so the configuration can be inspected. Going from
 * READY to PAUSED opens the IEEE 1394 bus (libdc1394): every GUID of the cluster must be
 * present, or the state change fails with an error naming the missing cameras. With a
 * `trigger` in the rig, each camera's external trigger is set to its mode and source and
 * switched on (the cameras then take a frame on each pulse; #tidragonflysrc:framerate is the
 * upper bound); without one the external trigger is switched off and the cameras run free.
 *
 * The source is live, as its cameras are: it does not preroll, and buffers carry the time they
 * were captured at (by the pipeline clock). A camera that stops delivering does not stall the
 * cluster: its frames are missing, and ticlustermux drops them (see #tidragonflysrc:stats).
 * docs/cluster-capture.md explains the set-up (GUIDs, /dev/fw* permissions).
 *
 * ## Example launch lines
 *
 * Cluster 0 of lab.yaml: the colour and the reference camera on screen:
 * |[
 * gst-launch-1.0 tidragonflysrc rig=lab.yaml cluster=0 ! ticlusterdemux name=d \
 *   d.src_colour ! queue ! videoconvert ! autovideosink \
 *   d.src_ref ! queue ! videoconvert ! autovideosink
 * ]|
 *
 * Cluster 2, whose colour camera has a GBRG Bayer pattern, at up to 30 frames/s:
 * |[
 * gst-launch-1.0 tidragonflysrc rig=lab.yaml cluster=2 bayer-pattern=gbrg framerate=30/1 ! \
 *   fakesink
 * ]|
 *
 * See also: #ticlustermux, #ticlusterdemux, #titrinocular
 */
#include <gst/gst.h>

#include <array>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "capture/iidc_bus.h"
#include "capture/iidc_config.h"
#include "core/error.h"
#include "core/rig.h"
#include "element_class.h"
#include "elements.h"
#include "gst/cluster_roles.h"
#include "gst/media_types.h"
#include "gst/object_lock.h"
#include "io/rig_file.h"
#include "param_flags.h"
#include "property_table.h"
#include "rig_properties.h"
#include "ti-enums.h"
#include "ticaptureenums.h"

GST_DEBUG_CATEGORY_STATIC(ti_dragonfly_src_debug);
#define GST_CAT_DEFAULT ti_dragonfly_src_debug

#define TI_TYPE_DRAGONFLY_SRC (ti_dragonfly_src_get_type())
G_DECLARE_FINAL_TYPE(TiDragonflySrc, ti_dragonfly_src, TI, DRAGONFLY_SRC, GstBin)

namespace {

using ti::gst::is_colour;
using ti::gst::kPadSuffix;
using ti::gst::kRoles;
using ti::gst::raw_format_name;
using ti::gst::role_text;

constexpr int kDefaultCluster = 0;
constexpr TiBayerPattern kDefaultBayer = TI_BAYER_PATTERN_RGGB;
constexpr int kDefaultFpsN = 15, kDefaultFpsD = 1;
constexpr int kDefaultCaptureWidth = 640, kDefaultCaptureHeight = 480;
constexpr guint64 kDefaultTolerance = 10 * GST_MSECOND;
constexpr guint64 kDefaultLatency = 50 * GST_MSECOND;

struct Settings {
  std::string rig;
  int cluster = kDefaultCluster;
  TiBayerPattern bayer = kDefaultBayer;
  int fps_n = kDefaultFpsN, fps_d = kDefaultFpsD;
  int capture_width = kDefaultCaptureWidth, capture_height = kDefaultCaptureHeight;
  guint64 tolerance = kDefaultTolerance;
  guint64 latency = kDefaultLatency;
  friend bool operator==(const Settings&, const Settings&) = default;
};

// The children made for one set of settings. Touched only in state changes (state lock held).
struct Built {
  Settings settings;
  ti::capture::IidcCluster iidc;
  std::vector<GstElement*> children;  // owned by the bin
};

struct Impl {
  Settings settings;           // guarded by the object lock
  GstElement* mux = nullptr;   // a reference, guarded by the object lock (for stats)
  std::optional<Built> built;  // state changes only
  GstPad* ghost = nullptr;
};

ti::plugin::PropertyTable<Impl> properties;

const char* bayer_name(TiBayerPattern p) {
  switch (p) {
    case TI_BAYER_PATTERN_BGGR:
      return "bggr";
    case TI_BAYER_PATTERN_GRBG:
      return "grbg";
    case TI_BAYER_PATTERN_GBRG:
      return "gbrg";
    case TI_BAYER_PATTERN_RGGB:
    default:
      return "rggb";
  }
}

// An element this bin needs is not installed.
struct MissingElement {
  std::string factory, package;
};

GstElement* make(const char* factory, const std::string& name, const char* package) {
  GstElement* e = gst_element_factory_make(factory, name.c_str());
  if (!e)
    throw MissingElement{factory, package};
  return e;
}

GstElement* capsfilter(const std::string& name, GstCaps* caps) {
  GstElement* f = make("capsfilter", name, "gstreamer1.0-plugins-base");
  g_object_set(f, "caps", caps, nullptr);
  gst_caps_unref(caps);
  return f;
}

}  // namespace

struct _TiDragonflySrc {
  GstBin parent;
  Impl* impl;
};

G_DEFINE_TYPE(TiDragonflySrc, ti_dragonfly_src, GST_TYPE_BIN)
GST_ELEMENT_REGISTER_DEFINE(tidragonflysrc, "tidragonflysrc", GST_RANK_NONE, TI_TYPE_DRAGONFLY_SRC)

static void teardown(TiDragonflySrc* self) {
  if (!self->impl->built)
    return;
  gst_ghost_pad_set_target(GST_GHOST_PAD(self->impl->ghost), nullptr);
  for (GstElement* child : self->impl->built->children) {
    gst_element_set_state(child, GST_STATE_NULL);
    gst_bin_remove(GST_BIN(self), child);
  }
  GstElement* mux =
      ti::gst::with_lock(self, [&] { return std::exchange(self->impl->mux, nullptr); });
  if (mux)
    gst_object_unref(mux);
  self->impl->built.reset();
}

// The cluster of the settings' rig file, with its IIDC settings in `built`. Posts an error and
// returns nullopt when the rig file or the cluster cannot be used.
static std::optional<ti::core::Cluster> find_cluster(TiDragonflySrc* self, const Settings& s,
                                                     Built& built) {
  if (s.rig.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND,
                      ("No rig file: set the rig property to the rig file (YAML) with the "
                       "cluster's camera GUIDs and calibration"),
                      (nullptr));
    return std::nullopt;
  }
  ti::core::Rig rig;
  try {
    rig = ti::io::load_rig(s.rig);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, OPEN_READ, ("Cannot use the rig file: %s", e.what()),
                      (nullptr));
    return std::nullopt;
  }
  const ti::core::Cluster* cluster = rig.find(s.cluster);
  if (!cluster) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("%s: cluster %d is not in the rig", s.rig.c_str(), s.cluster), (nullptr));
    return std::nullopt;
  }
  try {
    built.iidc = ti::capture::iidc_cluster(*cluster);
  } catch (const std::exception& e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s: %s", s.rig.c_str(), e.what()), (nullptr));
    return std::nullopt;
  }
  return *cluster;
}

// Camera `r`'s chain, in link order: dc1394src, the capture caps, debayering for the colour
// camera, then scaling and conversion to the size and format the rig calibrates it for. Throws
// MissingElement (the chain's elements made so far are freed).
static std::vector<GstElement*> camera_chain(int r, const Settings& s, const ti::core::Camera& cam,
                                             std::uint64_t guid) {
  const std::string role = role_text(r);
  std::vector<GstElement*> chain;
  try {
    GstElement* src = make("dc1394src", "src_" + role, "gstreamer1.0-plugins-bad");
    g_object_set(src, "guid", ti::capture::format_guid(guid).c_str(), nullptr);
    chain.push_back(src);
    GstCaps* capture = is_colour(r) ? gst_caps_new_simple("video/x-bayer", "format", G_TYPE_STRING,
                                                          bayer_name(s.bayer), nullptr)
                                    : gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING,
                                                          "GRAY8", nullptr);
    gst_caps_set_simple(capture, "width", G_TYPE_INT, s.capture_width, "height", G_TYPE_INT,
                        s.capture_height, "framerate", GST_TYPE_FRACTION, s.fps_n, s.fps_d,
                        nullptr);
    chain.push_back(capsfilter("capture_" + role, capture));
    if (is_colour(r))
      chain.push_back(make("bayer2rgb", "debayer", "gstreamer1.0-plugins-bad"));
    chain.push_back(make("videoscale", "scale_" + role, "gstreamer1.0-plugins-base"));
    chain.push_back(make("videoconvert", "convert_" + role, "gstreamer1.0-plugins-base"));
    chain.push_back(capsfilter(
        "size_" + role,
        gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, raw_format_name(r), "width",
                            G_TYPE_INT, cam.width, "height", G_TYPE_INT, cam.height, nullptr)));
  } catch (...) {
    for (GstElement* e : chain)
      gst_object_unref(gst_object_ref_sink(e));
    throw;
  }
  return chain;
}

// Links each camera's chain and its end to the muxer's input for the camera.
static void link_chains(const std::array<std::vector<GstElement*>, kRoles>& chains,
                        GstElement* mux) {
  for (int r = 0; r < kRoles; ++r) {
    bool linked = true;
    for (std::size_t i = 0; i + 1 < chains[r].size(); ++i)
      linked = linked && gst_element_link(chains[r][i], chains[r][i + 1]);
    const std::string sink = std::string("sink_") + kPadSuffix[r];
    linked = linked && gst_element_link_pads(chains[r].back(), "src", mux, sink.c_str());
    if (!linked)
      throw ti::core::Error("cannot link the " + role_text(r) + " camera's elements");
  }
}

// Makes the children for the current settings (unless they are made already). Posts an error
// and returns false when the rig or an element is missing.
static bool build(TiDragonflySrc* self) {
  const Settings s = ti::gst::locked_copy(self, self->impl->settings);
  if (self->impl->built && self->impl->built->settings == s)
    return true;
  teardown(self);
  Built built;
  built.settings = s;
  const std::optional<ti::core::Cluster> cluster = find_cluster(self, s, built);
  if (!cluster)
    return false;

  std::vector<GstElement*> made;
  try {
    GstElement* mux = make("ticlustermux", "mux", "the teleimmersion plugin");
    made.push_back(mux);
    g_object_set(mux, "rig", s.rig.c_str(), "cluster", s.cluster, "tolerance", s.tolerance,
                 "latency", s.latency, nullptr);
    std::array<std::vector<GstElement*>, kRoles> chains;
    for (int r = 0; r < kRoles; ++r) {
      chains[r] = camera_chain(r, s, cluster->cameras[r], built.iidc.guids[r]);
      made.insert(made.end(), chains[r].begin(), chains[r].end());
    }
    for (GstElement* e : made)
      gst_bin_add(GST_BIN(self), e);
    built.children = made;
    made.clear();  // the bin owns them now
    link_chains(chains, mux);
    GstPad* mux_src = gst_element_get_static_pad(mux, "src");
    gst_ghost_pad_set_target(GST_GHOST_PAD(self->impl->ghost), mux_src);
    gst_object_unref(mux_src);
    {
      const ti::gst::ObjectLock lock(self);
      self->impl->mux = GST_ELEMENT(gst_object_ref(mux));
    }
  } catch (const MissingElement& m) {
    for (GstElement* e : made)
      gst_object_unref(gst_object_ref_sink(e));
    self->impl->built = std::move(built);
    teardown(self);
    GST_ELEMENT_ERROR(
        self, CORE, MISSING_PLUGIN,
        ("The GStreamer element %s is missing (install %s)", m.factory.c_str(), m.package.c_str()),
        (nullptr));
    return false;
  } catch (const std::exception& e) {
    self->impl->built = std::move(built);
    teardown(self);
    GST_ELEMENT_ERROR(self, CORE, FAILED, ("Cannot build the cluster: %s", e.what()), (nullptr));
    return false;
  }
  // Children made during READY -> PAUSED join the bin's current state; the bin's own state
  // change then takes them further.
  if (GST_STATE(self) != GST_STATE_NULL)
    for (GstElement* child : built.children)
      gst_element_set_state(child, GST_STATE(self));
  GST_INFO_OBJECT(self, "cluster %d of %s: %s, %s, %s, %s", s.cluster, s.rig.c_str(),
                  ti::capture::format_guid(built.iidc.guids[0]).c_str(),
                  ti::capture::format_guid(built.iidc.guids[1]).c_str(),
                  ti::capture::format_guid(built.iidc.guids[2]).c_str(),
                  ti::capture::format_guid(built.iidc.guids[3]).c_str());
  self->impl->built = std::move(built);
  return true;
}

// Checks that every camera of the cluster is on the bus and sets up its trigger. Posts an error
// and returns false otherwise.
static bool prepare_cameras(TiDragonflySrc* self) {
  const Built& b = *self->impl->built;
  std::optional<ti::capture::IidcBus> bus;
  std::vector<std::uint64_t> on_bus;
  std::string bus_error;
  try {
    bus.emplace();
    on_bus = bus->camera_guids();
  } catch (const std::exception& e) {
    bus_error = e.what();
  }
  const std::string missing = ti::capture::missing_cameras(b.iidc, on_bus, bus_error);
  if (!missing.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND, ("%s", missing.c_str()),
                      ("rig file %s; a camera is found when it is connected and powered and "
                       "/dev/fw* is readable and writable (see docs/cluster-capture.md)",
                       b.settings.rig.c_str()));
    return false;
  }
  for (int r = 0; r < kRoles; ++r) {
    try {
      bus->set_trigger(b.iidc.guids[r], b.iidc.trigger);
    } catch (const std::exception& e) {
      GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                        ("cluster %d: cannot set up the trigger of the %s camera: %s", b.iidc.id,
                         role_text(r).c_str(), e.what()),
                        (nullptr));
      return false;
    }
  }
  if (b.iidc.trigger)
    GST_INFO_OBJECT(self, "cluster %d: external trigger mode %d, source %d", b.iidc.id,
                    b.iidc.trigger->mode, b.iidc.trigger->source);
  else
    GST_INFO_OBJECT(self, "cluster %d: no trigger, the cameras run free", b.iidc.id);
  return true;
}

static GstStateChangeReturn ti_dragonfly_src_change_state(GstElement* element,
                                                          GstStateChange transition) {
  TiDragonflySrc* self = TI_DRAGONFLY_SRC(element);
  switch (transition) {
    case GST_STATE_CHANGE_NULL_TO_READY:
      if (!build(self))
        return GST_STATE_CHANGE_FAILURE;
      break;
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      // Before the children start: dc1394src would open the first camera it finds.
      if (!build(self) || !prepare_cameras(self))
        return GST_STATE_CHANGE_FAILURE;
      break;
    default:
      break;
  }
  return GST_ELEMENT_CLASS(ti_dragonfly_src_parent_class)->change_state(element, transition);
}

static void ti_dragonfly_src_finalize(GObject* object) {
  TiDragonflySrc* self = TI_DRAGONFLY_SRC(object);
  if (self->impl->mux)
    gst_object_unref(self->impl->mux);
  delete self->impl;
  G_OBJECT_CLASS(ti_dragonfly_src_parent_class)->finalize(object);
}

// Long as one piece: the vfunc table, then one spec per property, in the order gst-inspect lists.
static void ti_dragonfly_src_class_init(TiDragonflySrcClass* klass) {
  GObjectClass* gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass* element_class = GST_ELEMENT_CLASS(klass);
  gobject_class->set_property = ti::plugin::set_table_property<TiDragonflySrc, properties>;
  gobject_class->get_property = ti::plugin::get_table_property<TiDragonflySrc, properties>;
  gobject_class->finalize = ti_dragonfly_src_finalize;
  element_class->change_state = ti_dragonfly_src_change_state;

  const auto ready_only = ti::plugin::kReadyOnly;
  ti::plugin::install_rig_properties(
      properties, gobject_class,
      "Rig file (YAML, docs/rig-file.md) with the cluster's camera GUIDs, "
      "trigger and calibration",
      &Settings::rig, &Settings::cluster, kDefaultCluster);
  properties.add(
      gobject_class,
      g_param_spec_enum("bayer-pattern", "Bayer pattern",
                        "Colour filter order of the colour camera's raw Bayer frames (the colour "
                        "Dragonfly sends rggb)",
                        TI_TYPE_BAYER_PATTERN, kDefaultBayer, ready_only),
      &Settings::bayer);
  properties.add(
      gobject_class,
      gst_param_spec_fraction("framerate", "Frame rate",
                              "IIDC frame rate asked of the cameras; with an external trigger "
                              "the trigger sets the rate and this is its upper bound",
                              1, 8, 240, 1, kDefaultFpsN, kDefaultFpsD, ready_only),
      [](Impl& impl, const GValue* v) {
        impl.settings.fps_n = gst_value_get_fraction_numerator(v);
        impl.settings.fps_d = gst_value_get_fraction_denominator(v);
      },
      [](const Impl& impl, GValue* v) {
        gst_value_set_fraction(v, impl.settings.fps_n, impl.settings.fps_d);
      });
  properties.add(
      gobject_class,
      g_param_spec_int("capture-width", "Capture width",
                       "Image width asked of the cameras (their IIDC video mode), before scaling "
                       "to the rig's calibrated size",
                       1, 65535, kDefaultCaptureWidth, ready_only),
      &Settings::capture_width);
  properties.add(
      gobject_class,
      g_param_spec_int("capture-height", "Capture height",
                       "Image height asked of the cameras (their IIDC video mode), before "
                       "scaling to the rig's calibrated size",
                       1, 65535, kDefaultCaptureHeight, ready_only),
      &Settings::capture_height);
  properties.add(
      gobject_class,
      g_param_spec_uint64("tolerance", "Tolerance",
                          "ticlustermux's tolerance: largest difference in capture time (ns) "
                          "between the frames of one cluster frame; at most 10 s",
                          0, 10 * GST_SECOND, kDefaultTolerance, ready_only),
      &Settings::tolerance);
  properties.add(gobject_class,
                 g_param_spec_uint64(
                     "latency", "Latency",
                     "ticlustermux's latency: how much longer (ns) than the tolerance it "
                     "waits for a camera's frame, for the time the conversions take; at most 10 s",
                     0, 10 * GST_SECOND, kDefaultLatency, ready_only),
                 &Settings::latency);
  properties.add_read_only_unlocked(
      gobject_class,
      g_param_spec_boxed("stats", "Statistics",
                         "The internal ticlustermux's stats (frames-out, frames-dropped, "
                         "missing-<camera>); unset before the element was first made READY",
                         GST_TYPE_STRUCTURE, ti::plugin::kReadOnly),
      [](GObject* object, GValue* value) {
        // The internal ticlustermux's, asked without this element's lock held.
        TiDragonflySrc* self = TI_DRAGONFLY_SRC(object);
        GstElement* mux = ti::gst::with_lock(self, [&] {
          return self->impl->mux ? GST_ELEMENT(gst_object_ref(self->impl->mux)) : nullptr;
        });
        GstStructure* stats = nullptr;
        if (mux) {
          g_object_get(mux, "stats", &stats, nullptr);
          gst_object_unref(mux);
        }
        g_value_take_boxed(value, stats);
      });

  g_autoptr(GstCaps) src_caps = gst_caps_from_string(ti::gst::kClusterTemplateCaps);
  gst_element_class_add_pad_template(
      element_class, gst_pad_template_new("src", GST_PAD_SRC, GST_PAD_ALWAYS, src_caps));
  ti::plugin::set_metadata(
      element_class, "IIDC camera cluster source", "Source/Video",
      "A cluster of Point Grey Dragonfly (or any IIDC 1394) cameras from the rig file: four "
      "dc1394src, conversion to the calibrated size, and ticlustermux");
  gst_type_mark_as_plugin_api(TI_TYPE_BAYER_PATTERN, (GstPluginAPIFlags)0);
  GST_DEBUG_CATEGORY_INIT(ti_dragonfly_src_debug, "tidragonflysrc", 0,
                          "IIDC camera cluster source");
}

static void ti_dragonfly_src_init(TiDragonflySrc* self) {
  self->impl = new Impl();
  GstPadTemplate* templ = gst_element_class_get_pad_template(GST_ELEMENT_GET_CLASS(self), "src");
  self->impl->ghost = gst_ghost_pad_new_no_target_from_template("src", templ);
  gst_element_add_pad(GST_ELEMENT(self), self->impl->ghost);
}
