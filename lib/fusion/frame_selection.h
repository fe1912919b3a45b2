// Which clusters' frames make up one fused frame.
//
// Each input (a cluster's stream) offers its next frame's running time, or nothing yet. A fused
// frame is the earliest offered frame together with every other input's frame that lies within
// the tolerance after it; inputs whose next frame is later belong to a later fused frame. Frame
// times only grow, so every frame is used once and none waits for another forever.
//
// Times are running times in nanoseconds (GstClockTime values; no GStreamer types here).
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace ti::fusion {

struct FrameSelection {
  std::uint64_t time_ns = 0;  // the fused frame's time: the earliest offered frame's
  std::vector<bool> members;  // per input: its offered frame belongs to this fused frame
};

// nullopt when no input offers a frame.
std::optional<FrameSelection> select_frame(std::span<const std::optional<std::uint64_t>> next_ns,
                                           std::uint64_t tolerance_ns);

}  // namespace ti::fusion
