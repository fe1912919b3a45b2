#include "frame_selection.h"

#include <algorithm>

namespace ti::fusion {

std::optional<FrameSelection> select_frame(std::span<const std::optional<std::uint64_t>> next_ns,
                                           std::uint64_t tolerance_ns) {
  std::optional<std::uint64_t> earliest;
  for (const auto& t : next_ns)
    if (t && (!earliest || *t < *earliest))
      earliest = *t;
  if (!earliest)
    return std::nullopt;
  FrameSelection s;
  s.time_ns = *earliest;
  s.members.resize(next_ns.size());
  for (std::size_t i = 0; i < next_ns.size(); ++i)
    s.members[i] = next_ns[i] && *next_ns[i] - *earliest <= tolerance_ns;
  return s;
}

}  // namespace ti::fusion
