// The timestamps of a source's frames (tistudiosrc): frame n is at base + (n - base frame) /
// frame rate, where a change of the rate mid-stream rebases the count so that time keeps going
// forwards, and a seek that comes before the rate is known waits for it. Times in nanoseconds,
// rounded as GStreamer's gst_util_uint64_scale (down) and gst_util_uint64_scale_ceil (up) round.
// Thread-safety: a value type; one thread.
#pragma once

#include <cstdint>
#include <optional>

namespace ti::studio {

// Nanoseconds of `frames` frames at fps_n / fps_d frames a second (rounded down; 0 without a
// rate).
std::uint64_t frames_duration_ns(std::uint64_t frames, int fps_n, int fps_d);

// A source's frame in the two times it shows: the stream's, and the performance's, which begins
// after the empty studio's first frames (tistudiosrc empty-frames).
struct SourceTime {
  double t_s = 0;            // stream time
  double performance_s = 0;  // since the performance began; 0 before
  bool empty = false;        // before the performance: nobody in the studio
};
// The frame at `time_ns` when the performance begins at `performance_start_ns`.
SourceTime source_time(std::uint64_t time_ns, std::uint64_t performance_start_ns);

// A source's clock that runs off the pipeline's (tistudiosrc clock-skew and clock-offset, a test
// setting for the fusion's matching by capture instant): a time its own clock reads as `ns` is
// offset + ns x (1 + ppm / 10^6) of the pipeline's running time, as a free-running camera whose
// oscillator is fast or slow and whose clock was set off. of() is nullopt before 0 (a frame the
// pipeline never sees).
struct ClockSkew {
  double ppm = 0;
  std::int64_t offset_ns = 0;
  bool none() const { return ppm == 0 && offset_ns == 0; }
  std::optional<std::uint64_t> of(std::uint64_t ns) const;
};

class FrameClock {
 public:
  // A new frame rate (> 0): the next frame keeps the time it would have had; a pending seek is
  // applied.
  void set_rate(int fps_n, int fps_d);
  // The next frame becomes the first at or after `from_ns` (counted from 0 at time 0), at once
  // when the rate is known, else when it is set.
  void seek(std::uint64_t from_ns);

  bool has_rate() const { return fps_n_ > 0; }
  int fps_n() const { return fps_n_; }
  int fps_d() const { return fps_d_; }
  // The time of `frame`; needs a rate.
  std::uint64_t time_ns(std::uint64_t frame) const;
  std::uint64_t next_frame() const { return next_frame_; }
  void advance() { ++next_frame_; }

 private:
  int fps_n_ = 0, fps_d_ = 1;
  std::uint64_t next_frame_ = 0, base_frame_ = 0, base_ns_ = 0;
  std::optional<std::uint64_t> pending_seek_ns_;
};

}  // namespace ti::studio
