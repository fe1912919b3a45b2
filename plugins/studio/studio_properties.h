// The properties of tistudiosrc: its Settings (what it renders, the files it reads, its output),
// their installation and what lib/studio makes of them, apart from the element that streams with
// them. Installed in this order (gst-inspect lists them so); the element adds its stats.
#pragma once

#include <gst/gst.h>

#include <string>

#include "io/bvh.h"
#include "param_flags.h"
#include "property_table.h"
#include "studio/calibration_pose.h"
#include "studio/studio.h"
#include "ti-enums.h"
#include "tistudioenums.h"

namespace ti::plugin::studio_src {

constexpr int kDefaultCluster = 0;
constexpr TiStudioOutput kDefaultOutput = TI_STUDIO_OUTPUT_CLUSTER;
constexpr const char* kDefaultBody = "procedural";
constexpr TiBvhUnit kDefaultUnit = TI_BVH_UNIT_AUTO;
constexpr guint64 kDefaultSeed = 0;
constexpr gboolean kDefaultNoise = TRUE;
constexpr int kDefaultEmptyFrames = 0;
constexpr gboolean kDefaultIsLive = FALSE;
constexpr gboolean kDefaultTrueSurface = FALSE;
constexpr double kDefaultClockSkew = 0;    // ppm
constexpr gint64 kDefaultClockOffset = 0;  // ns
constexpr double kMaxClockSkew = 100000;   // ppm: 10 %
constexpr gint64 kMaxClockOffset = 10 * GST_SECOND;

struct Settings {
  int cluster = kDefaultCluster;
  std::string rig;
  std::string motion;
  TiBvhUnit bvh_unit = kDefaultUnit;
  std::string body = kDefaultBody;
  guint64 seed = kDefaultSeed;
  bool noise = kDefaultNoise;
  int empty_frames = kDefaultEmptyFrames;
  TiStudioOutput output = kDefaultOutput;
  bool is_live = kDefaultIsLive;
  bool true_surface = kDefaultTrueSurface;
  TiStartPose start_pose = TI_START_POSE_NONE;
  std::string board;        // empty: the performer
  std::string calibration;  // empty: the caps carry the true rig's calibration
  double clock_skew_ppm = kDefaultClockSkew;
  gint64 clock_offset_ns = kDefaultClockOffset;
};

// The GObject enumerations name the library's values in the library's order.
static_assert(int(ti::io::BvhUnit::kAuto) == TI_BVH_UNIT_AUTO &&
              int(ti::io::BvhUnit::kMetre) == TI_BVH_UNIT_M &&
              int(ti::io::BvhUnit::kCentimetre) == TI_BVH_UNIT_CM &&
              int(ti::io::BvhUnit::kMillimetre) == TI_BVH_UNIT_MM &&
              int(ti::io::BvhUnit::kInch) == TI_BVH_UNIT_INCH &&
              int(ti::io::BvhUnit::kFoot) == TI_BVH_UNIT_FOOT &&
              int(ti::io::BvhUnit::kCmu) == TI_BVH_UNIT_CMU);
static_assert(int(ti::studio::StudioOutput::kCluster) == TI_STUDIO_OUTPUT_CLUSTER &&
              int(ti::studio::StudioOutput::kRgbd) == TI_STUDIO_OUTPUT_RGBD &&
              int(ti::studio::StudioOutput::kColour) == TI_STUDIO_OUTPUT_COLOUR);
static_assert(int(ti::studio::CalibrationPose::kNone) == TI_START_POSE_NONE &&
              int(ti::studio::CalibrationPose::kT) == TI_START_POSE_T &&
              int(ti::studio::CalibrationPose::kA) == TI_START_POSE_A);

inline ti::studio::StudioSettings studio_settings(const Settings& s) {
  ti::studio::StudioSettings ss;
  ss.cluster = s.cluster;
  ss.motion_path = s.motion;
  ss.bvh_unit = ti::io::BvhUnit(s.bvh_unit);
  ss.body = s.body;
  ss.seed = s.seed;
  ss.noise.enabled = s.noise;
  ss.start_pose = ti::studio::CalibrationPose(s.start_pose);
  return ss;
}

// Installs the properties into `table`, for an Impl with `Settings settings`; returns the id of
// is-live (which the element also tells GstBaseSrc).
// Long as one piece: one spec per property, in the order gst-inspect lists.
template <class Impl>
guint install_properties(PropertyTable<Impl>& table, GObjectClass* klass) {
  const auto ready_only = kReadyOnly;
  table.add(klass,
            g_param_spec_int("cluster", "Cluster", "Which cluster of the rig to render (its id)", 0,
                             255, kDefaultCluster, ready_only),
            &Settings::cluster);
  table.add(
      klass,
      g_param_spec_string("rig", "Rig file",
                          "Rig file (YAML) to render with; when it does not exist, the studio's "
                          "own rig is written there. Unset: the studio's rig, not written",
                          nullptr, ready_only),
      &Settings::rig);
  table.add(
      klass,
      g_param_spec_string("motion", "Motion",
                          "Empty: the procedural tai-chi form (endless); else a BVH file, played "
                          "at the stream's frame rate, EOS at its end",
                          "", ready_only),
      &Settings::motion, EmptyString::kEmpty);
  table.add(
      klass,
      g_param_spec_enum("bvh-unit", "BVH unit",
                        "Length unit of the BVH file (auto: guessed from the skeleton's height)",
                        TI_TYPE_BVH_UNIT, kDefaultUnit, ready_only),
      &Settings::bvh_unit);
  table.add(
      klass,
      g_param_spec_string("body", "Body",
                          "The performer's body: procedural (about 46,000 triangles), "
                          "procedural-fine (about 157,000, slower), or the path of a MakeHuman "
                          "asset directory (base.obj, default.mhskel, default_weights.mhw)",
                          kDefaultBody, ready_only),
      [](Impl& impl, const GValue* value) {  // unset or empty: the default
        const char* text = g_value_get_string(value);
        impl.settings.body = text && *text ? text : kDefaultBody;
      },
      [](const Impl& impl, GValue* value) {
        g_value_set_string(value, impl.settings.body.c_str());
      });
  table.add(klass,
            g_param_spec_uint64("seed", "Seed", "Seed of the sensor noise (same seed, same bytes)",
                                0, G_MAXUINT64, kDefaultSeed, ready_only),
            &Settings::seed);
  table.add(klass,
            g_param_spec_boolean("noise", "Noise", "Add sensor noise to the camera images",
                                 kDefaultNoise, ready_only),
            &Settings::noise);
  table.add(
      klass,
      g_param_spec_int("empty-frames", "Empty frames",
                       "Frames of the empty studio before the performer appears (a background "
                       "plate for background subtraction, as a real session records the room "
                       "before the person steps in); the performance starts after them",
                       0, G_MAXINT, kDefaultEmptyFrames, ready_only),
      &Settings::empty_frames);
  table.add(
      klass,
      g_param_spec_enum("output", "Output",
                        "cluster: the four images (video/x-ti-cluster); rgbd: ground-truth depth "
                        "and colour (video/x-ti-rgbd); colour: the colour camera (video/x-raw)",
                        TI_TYPE_STUDIO_OUTPUT, kDefaultOutput, ready_only),
      &Settings::output);
  const guint is_live = table.add(
      klass,
      g_param_spec_boolean("is-live", "Is live",
                           "Act as a live source: frame n is captured at n / rate of the "
                           "pipeline's running time, the instant all live sources share (as "
                           "triggered cameras), and delivered when it is rendered",
                           kDefaultIsLive, ready_only),
      &Settings::is_live);
  table.add(
      klass,
      g_param_spec_boolean(
          "true-surface", "True surface",
          "Also attach the performer's true surface to every frame's pose meta: the posed mesh and "
          "each vertex's lit colour (about 0.6 MB a frame), for measuring fidelity to the person "
          "(ticompare fidelity=true)",
          kDefaultTrueSurface, ready_only),
      &Settings::true_surface);
  table.add(
      klass,
      g_param_spec_enum("start-pose", "Start pose",
                        "none: the motion from its first frame; t-pose, a-pose: the performer "
                        "first holds that calibration pose for 1.5 s, then moves into the motion "
                        "over 1 s (for tiskelenc and tiskeltrack starting without a known pose)",
                        TI_TYPE_START_POSE, TI_START_POSE_NONE, ready_only),
      &Settings::start_pose);
  table.add(klass,
            g_param_spec_string(
                "board", "Calibration board",
                "Empty: the performer. Else a chessboard, SQUARESxSQUARES@SIDE[+MARGIN] in metres "
                "(e.g. 9x6@0.08+0.04), carried through the room instead of the performer, for "
                "ti-calibrate (docs/calibration.md); no pose meta",
                "", ready_only),
            &Settings::board, EmptyString::kEmpty);
  table.add(
      klass,
      g_param_spec_string(
          "calibration", "Calibration file",
          "Empty: the caps carry the true rig's calibration. Else a rig file (e.g. "
          "ti-calibrate's) whose calibration the caps carry, as a real camera's source carries "
          "its calibration; the images are still rendered with the true rig",
          "", ready_only),
      &Settings::calibration, EmptyString::kEmpty);
  table.add(klass,
            g_param_spec_double(
                "clock-skew", "Clock skew",
                "A test setting: the source's clock runs this many parts per million fast "
                "(negative: slow), so that frame n is captured, rendered and stamped at "
                "clock-offset + n / rate x (1 + clock-skew / 10^6) of the running time instead "
                "of n / rate, as a free-running camera's; for testing the fusion's matching by "
                "capture instant",
                -kMaxClockSkew, kMaxClockSkew, kDefaultClockSkew, ready_only),
            &Settings::clock_skew_ppm);
  table.add(
      klass,
      g_param_spec_int64("clock-offset", "Clock offset",
                         "A test setting: the source's clock is this many nanoseconds ahead "
                         "(negative: behind) of the pipeline's, added to every frame's time "
                         "(see clock-skew); frames that would fall before 0 are not produced",
                         -kMaxClockOffset, kMaxClockOffset, kDefaultClockOffset, ready_only),
      [](Impl& impl, const GValue* value) {
        impl.settings.clock_offset_ns = g_value_get_int64(value);
      },
      [](const Impl& impl, GValue* value) {
        g_value_set_int64(value, impl.settings.clock_offset_ns);
      });
  gst_type_mark_as_plugin_api(TI_TYPE_STUDIO_OUTPUT, (GstPluginAPIFlags)0);
  gst_type_mark_as_plugin_api(TI_TYPE_BVH_UNIT, (GstPluginAPIFlags)0);
  return is_live;
}

}  // namespace ti::plugin::studio_src
