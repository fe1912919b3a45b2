// Rate control for the skeleton codec: a bitrate to live within instead of a residual level.
//
// The controller holds every window of `window_s` seconds (by default 1 s: fps frames, sliding
// frame by frame) within +-tolerance of the target, key frames included. Each frame gets a byte
// budget from the sizes of the frames before it in its windows:
//
// - the frame must keep the window that ends with it inside the band (with a margin): that sets
//   its least and most bytes;
// - when a key frame is due within the window (the encoder's interval), the frames before it
//   leave room for the key frame's expected size in the window they share with it;
// - within those bounds the budget steers the window's total back towards the target.
//
// A key frame may take at most about a fifth of a window above its share (`key_cap()`): two
// windows one frame apart differ by the frame that enters and the one that leaves, so a key frame
// larger than that would make the window that follows it fall below the band when it leaves, or
// the one before it rise above. The encoder meets a key frame's cap by trying its key-frame
// settings from the highest that fits down (the frame is coded again: a key frame depends on
// nothing before it), and a delta frame's budget by the settings whose expected size fits, from a
// size model learnt on the stream (the expected size of every rung is a nominal curve times a
// factor that follows the sizes the stream gave).
//
// The settings are rungs of a ladder, from motion only (level 0) through residual levels 2 to 100
// % to level 100 with finer radius steps and better colour; key frames have their own ladder of
// grid density and JPEG qualities.
//
// Thread-safety: one controller per stream; not reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "skel_codec.h"

namespace ti::codec {

struct RateControlOptions {
  double bitrate_kbps = 1000;  // > 0
  double fps = 15;             // frames per second, > 0
  double window_s = 1;         // the windows held within the band, >= 1 frame
  double tolerance = 0.1;      // the band: +-10 % of the target
  double margin = 0.03;        // aimed within the band by this share of the target
};

// A rung of the delta frames' ladder (applied over the stream's own options).
struct DeltaRung {
  int residual_level = 0;
  int jpeg_quality = 25;
  double depth_step_mm = 4;
  double noisy_step = 0.5;
  double nominal_bytes = 0;  // on the studio's tai chi from true depth, 75,000 points
};

struct KeyRung {
  double grid_density = 1;
  int model_radius_quality = 75;
  int model_jpeg_quality = 50;
  double nominal_bytes = 0;
};

const std::vector<DeltaRung>& delta_ladder();
const std::vector<KeyRung>& key_ladder();

// What the controller chose for a frame, and what came of it.
struct RateDecision {
  bool key = false;
  int rung = 0;             // of the frame's ladder
  double budget_bytes = 0;  // the frame's budget (a key frame's: the room it had)
  double min_bytes = 0;     // what the window that ends with it needs at least
  std::size_t bytes = 0;    // what it took
  double window_kbps = 0;   // the last window's rate, this frame included
  double target_kbps = 0;
};

class RateController {
 public:
  // Throws core::Error for options out of range.
  explicit RateController(const RateControlOptions& options = {});
  const RateControlOptions& options() const { return options_; }
  // A new target (or frame rate) takes effect from the next frame: the frames before count as if
  // coded for it, so that the first window after the change is held to it.
  void set_options(const RateControlOptions& options);

  // The window in frames, its target in bytes, a key frame's cap, and what the window that would
  // end with a key frame now leaves it (at most the cap).
  int window_frames() const;
  double window_bytes() const;
  double key_cap() const;
  double key_room() const;

  // Delta frames: the options for the next frame (`base` with the chosen rung's settings), the
  // key frame due in `frames_to_key` frames (-1: none planned).
  SkelEncoderOptions delta_options(const SkelEncoderOptions& base, int frames_to_key,
                                   RateDecision& decision);
  // Key frames: the rung to try first (of key_ladder()) and the options for rung `rung`.
  int first_key_rung() const;
  static SkelEncoderOptions key_options(const SkelEncoderOptions& base, int rung);
  int last_key_rung() const { return key_rung_; }
  // Whether a key frame of `bytes` fits this frame's room.
  bool key_fits(std::size_t bytes) const;

  // After a frame went out: its size (and, for the size models, the rung it was coded at).
  void update(RateDecision& decision, std::size_t bytes);

 private:
  double history_sum(int frames) const;  // of the last `frames` frames
  int key_rung_for(double bytes) const;  // the highest key rung expected within `bytes`
  double expected_key_bytes() const;

  RateControlOptions options_;
  std::deque<double> sizes_;   // the last window's frames, oldest first (scaled to the
                               // target after a change)
  std::deque<double> actual_;  // ... as they were
  double delta_factor_ = 1;    // actual / nominal at the rungs used
  double key_factor_ = 1;
  bool seen_delta_ = false, seen_key_ = false;
  int key_rung_ = 0;  // the last key frame's
};

// Codes one frame at the controller's rate: a key frame (when `key`, or when the encoder makes
// one) at the highest key rung that fits its cap, trying lower ones (the frame coded again); a
// delta frame at the rung its budget affords. `frames_to_key` as above. Throws what
// SkelEncoder::encode throws.
void encode_at_rate(SkelEncoder& encoder, RateController& rate, const SkelEncoderOptions& base,
                    const core::PointCloud& cloud, const core::Pose& pose, bool key,
                    int frames_to_key, std::vector<std::uint8_t>& out, SkelEncodeStats& stats,
                    RateDecision& decision);

}  // namespace ti::codec
