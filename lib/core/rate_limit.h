// Reports that come at most once per interval per kind, with a count of what happened in
// between: a receiver that anyone can send to must not post a warning per bad packet.
//
// Thread-safety: none; one user at a time (an element calls it under its lock or from its
// streaming thread).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace ti::core {

template <std::size_t Kinds>
class RateLimiter {
 public:
  static constexpr std::uint64_t kSecondNs = 1'000'000'000;

  explicit RateLimiter(std::uint64_t interval_ns = kSecondNs) : interval_ns_(interval_ns) {}

  // One event of `kind` at `now_ns` (a monotonic clock). True when it is to be reported now;
  // `events` is then how many of this kind it stands for (itself and those held back since the
  // last report).
  bool event(std::size_t kind, std::uint64_t now_ns, std::uint64_t& events) {
    Kind& k = kinds_.at(kind);
    ++k.held;
    if (k.reported && now_ns - k.last_ns < interval_ns_)
      return false;
    k.reported = true;
    k.last_ns = now_ns;
    events = k.held;
    k.held = 0;
    return true;
  }

  void reset() { kinds_ = {}; }

 private:
  struct Kind {
    bool reported = false;
    std::uint64_t last_ns = 0;
    std::uint64_t held = 0;
  };
  std::uint64_t interval_ns_;
  std::array<Kind, Kinds> kinds_{};
};

}  // namespace ti::core
