// What a real cluster of IIDC (IEEE 1394) cameras needs from the rig file, checked before any
// hardware is touched: every camera's GUID (64 bits, written in hexadecimal) and the trigger
// settings. Also the message for cameras that are not on the bus.
//
// Errors are core::Error naming the cluster and the camera roles, e.g.
//   "cluster 3: no IEEE 1394 GUID for the reference and colour cameras"
//   "cluster 3: IIDC camera 00b09d0100a1b2c3 (reference) not found on the IEEE 1394 bus
//    (0 cameras found)"
//
// Thread-safety: pure functions.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/rig.h"

namespace ti::capture {

// 1 to 16 hexadecimal digits, optionally after "0x"; nullopt for anything else.
std::optional<std::uint64_t> parse_guid(std::string_view text);
// 16 lower-case hexadecimal digits, as in rig files.
std::string format_guid(std::uint64_t guid);

// The IIDC trigger modes libdc1394 can set: 0 to 5, 14 and 15 (the rig file allows 0..15).
bool is_iidc_trigger_mode(int mode);

struct IidcCluster {
  int id = 0;
  std::array<std::uint64_t, core::kCamerasPerCluster> guids{};  // indexed by CameraRole
  std::optional<core::Trigger> trigger;
};

// Throws when a camera has no GUID or one that is not hexadecimal, when two cameras share a
// GUID, or when the trigger mode is not one of is_iidc_trigger_mode().
IidcCluster iidc_cluster(const core::Cluster& cluster);

// "" when every camera of `cluster` is among `on_bus`; otherwise the message naming the missing
// cameras (GUID and role) and what the bus holds. A non-empty `bus_error` says the bus could not
// be read at all (every camera is then missing).
std::string missing_cameras(const IidcCluster& cluster, const std::vector<std::uint64_t>& on_bus,
                            const std::string& bus_error = "");

}  // namespace ti::capture
