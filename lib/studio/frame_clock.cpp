#include "studio/frame_clock.h"

#include <algorithm>
#include <cmath>

namespace ti::studio {

namespace {

constexpr std::uint64_t kSecondNs = 1000000000;

std::uint64_t scale(std::uint64_t v, std::uint64_t num, std::uint64_t den, bool up) {
  const unsigned __int128 p = static_cast<unsigned __int128>(v) * num;
  return static_cast<std::uint64_t>(up ? (p + den - 1) / den : p / den);
}

}  // namespace

std::uint64_t frames_duration_ns(std::uint64_t frames, int fps_n, int fps_d) {
  return fps_n > 0 ? scale(frames, kSecondNs * std::uint64_t(fps_d), std::uint64_t(fps_n), false)
                   : 0;
}

SourceTime source_time(std::uint64_t time_ns, std::uint64_t performance_start_ns) {
  const double second = double(kSecondNs);
  return {.t_s = double(time_ns) / second,
          .performance_s = double(time_ns - std::min(time_ns, performance_start_ns)) / second,
          .empty = time_ns < performance_start_ns};
}

std::optional<std::uint64_t> ClockSkew::of(std::uint64_t ns) const {
  if (none())
    return ns;
  // ns x ppm / 10^6 in long double: exact to the nanosecond for a day of stream at 10^5 ppm.
  const long double t =
      static_cast<long double>(ns) * (1.0L + static_cast<long double>(ppm) / 1e6L) +
      static_cast<long double>(offset_ns);
  if (t < 0)
    return std::nullopt;
  return static_cast<std::uint64_t>(std::llround(t));
}

void FrameClock::set_rate(int fps_n, int fps_d) {
  if (fps_n_ > 0 && (fps_n_ != fps_n || fps_d_ != fps_d)) {
    base_ns_ = time_ns(next_frame_);
    base_frame_ = next_frame_;
  }
  fps_n_ = fps_n;
  fps_d_ = fps_d;
  if (pending_seek_ns_)
    seek(*pending_seek_ns_);
}

void FrameClock::seek(std::uint64_t from_ns) {
  base_frame_ = 0;
  base_ns_ = 0;
  next_frame_ = 0;
  if (fps_n_ > 0) {
    next_frame_ = scale(from_ns, std::uint64_t(fps_n_), kSecondNs * std::uint64_t(fps_d_), true);
    pending_seek_ns_.reset();
  } else {
    pending_seek_ns_ = from_ns;
  }
}

std::uint64_t FrameClock::time_ns(std::uint64_t frame) const {
  return base_ns_ + frames_duration_ns(frame - base_frame_, fps_n_, fps_d_);
}

}  // namespace ti::studio
