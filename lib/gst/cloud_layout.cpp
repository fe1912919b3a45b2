#include "cloud_layout.h"

#include <bit>
#include <cstring>

#include "core/error.h"

namespace ti::gst {

static_assert(std::endian::native == std::endian::little,
              "application/x-ti-cloud is little-endian; this host is not");

namespace {

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <typename T>
void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

}  // namespace

Eigen::Vector3f CloudView::position(std::size_t i) const {
  float v[3];
  std::memcpy(v, xyz + 12 * i, sizeof v);
  return {v[0], v[1], v[2]};
}

core::PointCloud CloudView::to_cloud() const {
  core::PointCloud cloud(count, has_cluster());
  if (count == 0)
    return cloud;
  std::memcpy(cloud.xyz().data(), xyz, 12 * count);
  std::memcpy(cloud.rgb().data(), rgb, 3 * count);
  if (has_cluster())
    std::memcpy(cloud.clusters().data(), cluster, count);
  return cloud;
}

std::size_t cloud_layout_bytes(std::size_t count, bool has_cluster) {
  return kCloudHeaderBytes + count * (has_cluster ? 16 : 15);
}

void write_cloud_layout(const core::PointCloud& cloud, std::span<std::uint8_t> out) {
  const std::size_t n = cloud.size();
  if (n > kCloudMaxPoints)
    throw core::Error("cloud: " + std::to_string(n) + " points is more than a buffer can hold");
  if (out.size() != cloud_layout_bytes(n, cloud.has_cluster()))
    throw core::Error("cloud: output size disagrees with the layout");
  std::uint8_t* p = out.data();
  std::memset(p, 0, kCloudHeaderBytes);
  std::memcpy(p, kCloudMagic.data(), 4);
  store<std::uint16_t>(p + 4, kCloudVersion);
  store<std::uint16_t>(p + 6, kCloudHeaderBytes);
  store<std::uint32_t>(p + 8, cloud.has_cluster() ? kCloudFlagCluster : 0u);
  store<std::uint32_t>(p + 12, static_cast<std::uint32_t>(n));
  if (n == 0)
    return;  // memcpy from an empty vector's null data is undefined
  p += kCloudHeaderBytes;
  std::memcpy(p, cloud.xyz().data(), 12 * n);
  std::memcpy(p + 12 * n, cloud.rgb().data(), 3 * n);
  if (cloud.has_cluster())
    std::memcpy(p + 15 * n, cloud.clusters().data(), n);
}

std::optional<CloudView> parse_cloud_layout(std::span<const std::uint8_t> bytes,
                                            std::string* error) {
  auto fail = [&](std::string msg) -> std::optional<CloudView> {
    if (error)
      *error = std::move(msg);
    return std::nullopt;
  };
  if (bytes.size() < 16)
    return fail("cloud buffer of " + std::to_string(bytes.size()) +
                " bytes is shorter than the header");
  const std::uint8_t* p = bytes.data();
  if (std::memcmp(p, kCloudMagic.data(), 4) != 0)
    return fail("cloud buffer: bad magic (not TICL)");
  const auto version = load<std::uint16_t>(p + 4);
  if (version != kCloudVersion)
    return fail("cloud buffer: unsupported version " + std::to_string(version));
  const auto header = load<std::uint16_t>(p + 6);
  if (header < kCloudHeaderBytes)
    return fail("cloud buffer: header size " + std::to_string(header) + " is less than " +
                std::to_string(kCloudHeaderBytes));
  if (bytes.size() < header)
    return fail("cloud buffer of " + std::to_string(bytes.size()) + " bytes is shorter than its " +
                std::to_string(header) + "-byte header");
  const auto flags = load<std::uint32_t>(p + 8);
  if (flags & ~kCloudKnownFlags)
    return fail("cloud buffer: unknown flags " + std::to_string(flags));
  const std::size_t n = load<std::uint32_t>(p + 12);
  const bool has_cluster = flags & kCloudFlagCluster;
  // n < 2^32, so this cannot overflow a 64-bit size_t.
  const std::size_t expected = header + n * (has_cluster ? 16 : 15);
  if (bytes.size() != expected)
    return fail("cloud buffer of " + std::to_string(bytes.size()) +
                " bytes disagrees with its header (" + std::to_string(n) + " points" +
                (has_cluster ? " with cluster index" : "") + " need " + std::to_string(expected) +
                " bytes)");
  CloudView v;
  v.count = n;
  v.flags = flags;
  v.xyz = p + header;
  v.rgb = v.xyz + 12 * n;
  v.cluster = has_cluster ? v.rgb + 3 * n : nullptr;
  return v;
}

}  // namespace ti::gst
