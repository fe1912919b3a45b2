// The byte layout of one application/x-ti-cloud buffer (docs/media-types.md), without GStreamer.
//
//   offset  size  field
//   0       4     magic "TICL"
//   4       2     version, uint16 = 1
//   6       2     header size in bytes, uint16 (32 in version 1; readers skip any extra)
//   8       4     flags, uint32: bit 0 = a cluster index array follows the colours
//   12      4     point count N, uint32
//   16      16    reserved, zero
//   H       12 N  float32 x, y, z per point (metres, world frame, y up)
//   H+12N   3 N   uint8 r, g, b per point
//   H+15N   N     uint8 cluster index per point (only when flag bit 0 is set)
//
// All integers and floats are little-endian. The buffer size is exactly the sum above; any other
// size is an error, as is an unknown flag bit or a version other than 1.
// Thread-safety: free functions without shared state.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "core/point_cloud.h"

namespace ti::gst {

inline constexpr std::array<std::uint8_t, 4> kCloudMagic = {'T', 'I', 'C', 'L'};
inline constexpr std::uint16_t kCloudVersion = 1;
inline constexpr std::uint16_t kCloudHeaderBytes = 32;
inline constexpr std::uint32_t kCloudFlagCluster = 1u << 0;
inline constexpr std::uint32_t kCloudKnownFlags = kCloudFlagCluster;
inline constexpr std::size_t kCloudMaxPoints = 0xffffffffu;

// A validated, read-only view of a cloud buffer's bytes. Arrays may be unaligned; the accessors
// copy values out. Valid while the bytes are.
struct CloudView {
  std::size_t count = 0;
  std::uint32_t flags = 0;
  const std::uint8_t* xyz = nullptr;      // 12 * count bytes
  const std::uint8_t* rgb = nullptr;      // 3 * count bytes
  const std::uint8_t* cluster = nullptr;  // count bytes, or nullptr

  bool has_cluster() const { return cluster != nullptr; }
  Eigen::Vector3f position(std::size_t i) const;
  core::Rgb8 colour(std::size_t i) const { return {rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]}; }
  std::uint8_t cluster_index(std::size_t i) const { return cluster ? cluster[i] : 0; }
  core::PointCloud to_cloud() const;
};

// Bytes of a buffer holding `count` points.
std::size_t cloud_layout_bytes(std::size_t count, bool has_cluster);

// Writes `cloud` into `out`, which must be exactly cloud_layout_bytes() long (throws core::Error
// otherwise, or when the cloud has more than kCloudMaxPoints points).
void write_cloud_layout(const core::PointCloud& cloud, std::span<std::uint8_t> out);

// Validates `bytes`; on failure returns nullopt and says why in `error`.
std::optional<CloudView> parse_cloud_layout(std::span<const std::uint8_t> bytes,
                                            std::string* error);

}  // namespace ti::gst
