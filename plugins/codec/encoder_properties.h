// The properties of tiskelenc that set the skeleton codec's options (ti::codec::
// SkelEncoderOptions: residual grids, key frame models, pose tolerance), the key-frame interval,
// the bitrate and what to do with unexplained points: the encoder's knobs, apart from the
// element that streams with them. Installed in this order (gst-inspect lists them so).
#pragma once

#include <gst/gst.h>

#include "codec/skel_codec.h"
#include "param_flags.h"
#include "property_table.h"
#include "ti-enums.h"
#include "ticodecenums.h"

namespace ti::plugin {

// Long as one piece: one spec per property, in the order gst-inspect lists.
template <class Impl, class Settings, class Unexplained>
void install_encoder_properties(PropertyTable<Impl>& table, GObjectClass* klass,
                                ti::codec::SkelEncoderOptions Settings::*options,
                                guint Settings::*key_interval, guint Settings::*bitrate_kbps,
                                Unexplained Settings::*unexplained, guint default_key_interval) {
  using Options = ti::codec::SkelEncoderOptions;
  const Options defaults{};
  const auto playing = kPlaying;
  table.add(
      klass,
      g_param_spec_int("residual-level", "Residual level",
                       "Share of the model grid's cells the residual maps of a delta frame have, "
                       "percent: 100 every cell, 25 a quarter (half the columns and rows), 0 the "
                       "motion alone",
                       0, 100, defaults.residual_level, playing),
      options, &Options::residual_level);
  table.add(klass,
            g_param_spec_int("jpeg-quality", "JPEG quality", "JPEG quality of the colour residuals",
                             1, 100, defaults.jpeg_quality, playing),
            options, &Options::jpeg_quality);
  table.add(
      klass,
      g_param_spec_uint("key-frame-interval", "Key frame interval",
                        "Frames from one key frame to the next (the model is rebuilt from the "
                        "cloud); 0: only the first and those requested by force-key-unit events",
                        0, G_MAXINT, default_key_interval, playing),
      key_interval);
  table.add(klass,
            g_param_spec_double("depth-step", "Depth step",
                                "Quantisation step of the radius residuals, millimetres", 0.1, 25.5,
                                defaults.depth_step_mm, playing),
            options, &Options::depth_step_mm);
  table.add(
      klass,
      g_param_spec_double("dead-zone", "Dead zone",
                          "Radius residuals are shrunk towards 0 by this many depth steps before "
                          "rounding (changes within the input's own noise cost nothing)",
                          0, 4, defaults.dead_zone, playing),
      options, &Options::dead_zone);
  table.add(klass,
            g_param_spec_double("grid-density", "Grid density",
                                "Cells of the link grids per point of the key frame (the original "
                                "method: 2); from the next key frame",
                                0.25, 4, defaults.grid_density, playing),
            options, &Options::grid_density);
  table.add(
      klass,
      g_param_spec_double("model-depth-step", "Model depth step",
                          "Step of the key frames' radius codes, millimetres (the codes reach "
                          "128 steps either side of each link's median radius)",
                          0.1, 25.5, defaults.model_depth_step_mm, playing),
      options, &Options::model_depth_step_mm);
  table.add(klass,
            g_param_spec_int("model-radius-quality", "Model radius quality",
                             "JPEG quality of the key frames' radius map", 1, 100,
                             defaults.model_radius_quality, playing),
            options, &Options::model_radius_quality);
  table.add(klass,
            g_param_spec_int("model-jpeg-quality", "Model JPEG quality",
                             "JPEG quality of the key frames' colour map", 1, 100,
                             defaults.model_jpeg_quality, playing),
            options, &Options::model_jpeg_quality);
  table.add(klass,
            g_param_spec_int("model-closing", "Model closing",
                             "3x3 dilations, then as many erosions, that close the holes between "
                             "samples in a key frame's surface",
                             0, 4, defaults.model_closing, playing),
            options, &Options::model_closing);
  table.add(klass,
            g_param_spec_int("smoothing", "Smoothing",
                             "On noisy input (see noise-threshold): each frame's cell radii are "
                             "smoothed over this many cells around them; 0: never",
                             0, 4, defaults.smoothing, playing),
            options, &Options::smoothing);
  table.add(klass,
            g_param_spec_double("noise-threshold", "Noise threshold",
                                "Input noise from which the input counts as noisy (smoothing, "
                                "residual-memory), millimetres: the spread of the radii within a "
                                "cell, measured at key frames (fused true depth about 0.6, "
                                "titrinocular depth about 13)",
                                0, 1000, defaults.noise_threshold_mm, playing),
            options, &Options::noise_threshold_mm);
  table.add(
      klass,
      g_param_spec_double("residual-memory", "Residual memory",
                          "On noisy input: each cell's radius and colour are the mean of its "
                          "last this many points (restarting when the surface moves beyond the "
                          "noise); 0: each frame's own",
                          0, 1000, defaults.residual_memory, playing),
      options, &Options::residual_memory);
  table.add(
      klass,
      g_param_spec_double("noisy-step", "Noisy step",
                          "On noisy input the radius residuals' step is at least this times the "
                          "measured noise (a finer step codes the noise that smoothing leaves)",
                          0, 2, defaults.noisy_step, playing),
      options, &Options::noisy_step);
  table.add(
      klass,
      g_param_spec_int("occupancy-level", "Occupancy level",
                       "Share of the model grid's cells, percent, whose blocks say where a delta "
                       "frame shows surface (at most residual-level)",
                       1, 100, defaults.occupancy_level, playing),
      options, &Options::occupancy_level);
  table.add(
      klass,
      g_param_spec_uint("bitrate", "Bitrate",
                        "Bitrate to hold, kbit/s: every 1 s window of the stream within 10 % of "
                        "it, key frames included, by choosing each frame's residual level, JPEG "
                        "quality and depth step and each key frame's grid density and model "
                        "qualities (those properties are then the encoder's, not yours); 0: no "
                        "rate control, residual-level rules",
                        0, 1000000, 0, playing),
      bitrate_kbps);
  table.add(
      klass,
      g_param_spec_double("pose-tolerance", "Pose tolerance",
                          "How far a delta frame's coded pose may move the body from the "
                          "tracked one, millimetres (each link's rotation and the root position "
                          "are quantised to it); from the next key frame",
                          0.1, 25.5, defaults.pose_tolerance_mm, playing),
      options, &Options::pose_tolerance_mm);
  gst_type_mark_as_plugin_api(TI_TYPE_UNEXPLAINED_POINTS, GstPluginAPIFlags(0));
  table.add(klass,
            g_param_spec_enum("unexplained-points", "Unexplained points",
                              "Points no link explains: nearest-link codes them on the link whose "
                              "cylinder is nearest (within 15 cm), drop leaves them out",
                              TI_TYPE_UNEXPLAINED_POINTS, TI_UNEXPLAINED_NEAREST_LINK, playing),
            unexplained);
}

}  // namespace ti::plugin
