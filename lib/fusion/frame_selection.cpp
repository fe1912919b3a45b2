#include "frame_selection.h"

#include <algorithm>

namespace ti::fusion {

namespace {

constexpr std::uint64_t kSecondNs = 1000000000;

std::uint64_t distance(std::uint64_t a, std::uint64_t b) {
  return a > b ? a - b : b - a;
}

std::optional<std::uint64_t> earliest_of(std::span<const std::optional<std::uint64_t>> next_ns) {
  std::optional<std::uint64_t> earliest;
  for (const auto& t : next_ns)
    if (t && (!earliest || *t < *earliest))
      earliest = *t;
  return earliest;
}

FrameSelection around(std::span<const std::optional<std::uint64_t>> next_ns, std::uint64_t instant,
                      std::uint64_t tolerance_ns) {
  FrameSelection s;
  s.time_ns = instant;
  s.members.resize(next_ns.size());
  for (std::size_t i = 0; i < next_ns.size(); ++i)
    s.members[i] = next_ns[i] && distance(*next_ns[i], instant) <= tolerance_ns;
  return s;
}

}  // namespace

std::optional<FrameSelection> select_frame(std::span<const std::optional<std::uint64_t>> next_ns,
                                           std::uint64_t tolerance_ns) {
  const std::optional<std::uint64_t> earliest = earliest_of(next_ns);
  if (!earliest)
    return std::nullopt;
  FrameSelection s;
  s.time_ns = *earliest;
  s.members.resize(next_ns.size());
  for (std::size_t i = 0; i < next_ns.size(); ++i)
    s.members[i] = next_ns[i] && *next_ns[i] - *earliest <= tolerance_ns;
  return s;
}

void CaptureInstants::set_rate(int fps_n, int fps_d) {
  if (fps_n == fps_n_ && fps_d == fps_d_)
    return;
  const std::optional<std::uint64_t> next = next_ns();
  fps_n_ = fps_n > 0 && fps_d > 0 ? fps_n : 0;
  fps_d_ = fps_n_ > 0 ? fps_d : 1;
  phase_ns_.reset();
  index_ = 0;
  if (next && fps_n_ > 0)
    place_next(*next);
}

std::uint64_t CaptureInstants::frames_ns(std::uint64_t index) const {
  return std::uint64_t(static_cast<unsigned __int128>(index) * kSecondNs * std::uint64_t(fps_d_) /
                       std::uint64_t(fps_n_));
}

std::uint64_t CaptureInstants::time_of(std::uint64_t index) const {
  return std::uint64_t(std::int64_t(frames_ns(index)) + *phase_ns_);
}

std::uint64_t CaptureInstants::index_near(std::uint64_t time_ns, std::int64_t phase_ns) const {
  const std::int64_t since = std::max<std::int64_t>(0, std::int64_t(time_ns) - phase_ns);
  const unsigned __int128 den = static_cast<unsigned __int128>(kSecondNs) * std::uint64_t(fps_d_);
  const unsigned __int128 num = static_cast<unsigned __int128>(since) * std::uint64_t(fps_n_);
  std::uint64_t k = std::uint64_t(num / den);
  auto at = [&](std::uint64_t i) { return std::uint64_t(std::int64_t(frames_ns(i)) + phase_ns); };
  if (distance(at(k + 1), time_ns) < distance(at(k), time_ns))
    ++k;
  return k;
}

void CaptureInstants::place_next(std::uint64_t time_ns) {
  if (phase_ns_) {
    const std::uint64_t k = index_near(time_ns, *phase_ns_);
    if (time_of(k) == time_ns) {
      index_ = k;
      return;
    }
  }
  // A new phase, with `time_ns` the instant of the frame count nearest to it (so that a grid in
  // phase with the frame rate's own times keeps exactly their rounding).
  index_ = index_near(time_ns, 0);
  phase_ns_ = std::int64_t(time_ns) - std::int64_t(frames_ns(index_));
}

std::optional<std::uint64_t> CaptureInstants::next_ns() const {
  if (fps_n_ == 0 || !phase_ns_)
    return std::nullopt;
  return time_of(index_);
}

FrameFate CaptureInstants::fate(std::uint64_t time_ns, std::uint64_t tolerance_ns,
                                bool in_last) const {
  if (last_) {
    if (fps_n_ > 0 ? time_ns <= *last_ + tolerance_ns
                   : time_ns <= *last_ || (!in_last && time_ns <= *last_ + tolerance_ns))
      return FrameFate::kLate;
  }
  const std::optional<std::uint64_t> next = next_ns();
  if (next && time_ns + tolerance_ns < *next)
    return FrameFate::kUnmatched;
  return FrameFate::kKeep;
}

std::optional<FrameSelection> CaptureInstants::select(
    std::span<const std::optional<std::uint64_t>> next_ns, std::uint64_t tolerance_ns) const {
  const std::optional<std::uint64_t> earliest = earliest_of(next_ns);
  if (!earliest)
    return std::nullopt;
  if (fps_n_ == 0)
    return select_frame(next_ns, tolerance_ns);
  const std::optional<std::uint64_t> next = this->next_ns();
  if (!next) {
    // The first instant: the median of the frames up to twice the tolerance after the earliest
    // (every frame of an instant lies there when each is within the tolerance of it).
    std::vector<std::uint64_t> first;
    for (const auto& t : next_ns)
      if (t && *t - *earliest <= 2 * tolerance_ns)
        first.push_back(*t);
    const auto mid = first.begin() + std::ptrdiff_t((first.size() - 1) / 2);
    std::nth_element(first.begin(), mid, first.end());
    return around(next_ns, *mid, tolerance_ns);
  }
  const FrameSelection at_next = around(next_ns, *next, tolerance_ns);
  if (std::find(at_next.members.begin(), at_next.members.end(), true) != at_next.members.end())
    return at_next;
  // A gap: no input has a frame for the next instant. The grid's instant nearest to the
  // earliest frame, or that frame when it is off the grid (the instants start again there).
  std::uint64_t instant = *earliest > *next ? time_of(index_near(*earliest, *phase_ns_)) : *next;
  if (distance(*earliest, instant) > tolerance_ns)
    instant = *earliest;
  return around(next_ns, instant, tolerance_ns);
}

void CaptureInstants::given(const FrameSelection& s,
                            std::span<const std::optional<std::uint64_t>> next_ns,
                            std::size_t inputs) {
  last_ = s.time_ns;
  if (fps_n_ == 0) {
    phase_ns_.reset();
    return;
  }
  place_next(s.time_ns);
  std::vector<std::int64_t> offsets;
  for (std::size_t i = 0; i < next_ns.size() && i < s.members.size(); ++i)
    if (s.members[i] && next_ns[i])
      offsets.push_back(std::int64_t(*next_ns[i]) - std::int64_t(s.time_ns));
  std::int64_t shift = 0;
  if (!offsets.empty() && 2 * offsets.size() > inputs) {
    // The lower median: with most clusters on the instant, exactly the instant.
    const auto mid = offsets.begin() + std::ptrdiff_t((offsets.size() - 1) / 2);
    std::nth_element(offsets.begin(), mid, offsets.end());
    shift = *mid;
  }
  const std::uint64_t following = time_of(index_ + 1);
  if (shift == 0) {
    ++index_;
    return;
  }
  place_next(std::uint64_t(std::max(std::int64_t(following) + shift, std::int64_t(s.time_ns) + 1)));
}

void CaptureInstants::skip_to(std::uint64_t time_ns) {
  if (fps_n_ == 0)
    return;
  place_next(time_ns);
  if (index_ > 0) {
    const std::uint64_t before = time_of(index_ - 1);
    if (!last_ || before > *last_)
      last_ = before;
  }
}

std::uint64_t CaptureInstants::rejoin_offset(std::uint64_t first_ns,
                                             std::uint64_t tolerance_ns) const {
  const std::optional<std::uint64_t> next = next_ns();
  const std::optional<std::uint64_t> after = next ? next : last_;
  if (!after || first_ns + tolerance_ns >= *after)
    return 0;
  return *after - first_ns;
}

}  // namespace ti::fusion
