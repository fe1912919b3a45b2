// A coloured point cloud stored as a structure of arrays.
//
// Positions are float32 x, y, z in metres in the world frame (y up), interleaved per point in one
// array; colours are uint8 r, g, b interleaved per point in a second array; an optional third array
// holds, per point, the index of the camera cluster that saw it. The arrays have exactly the layout
// of the `application/x-ti-cloud` buffer body (docs/media-types.md), so converting is a copy.
//
// Thread-safety: a value type; concurrent reads are safe, writes need external locking.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::core {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

struct BoundingBox {
  Eigen::Vector3f min_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f max_m = Eigen::Vector3f::Zero();
};

class PointCloud {
 public:
  PointCloud() = default;
  // A cloud of `n` points at the origin, black, with a zeroed cluster array if `with_cluster`.
  explicit PointCloud(std::size_t n, bool with_cluster = false);

  std::size_t size() const { return rgb_.size() / 3; }
  bool empty() const { return rgb_.empty(); }
  bool has_cluster() const { return has_cluster_; }

  void reserve(std::size_t n);
  void resize(std::size_t n);
  void clear();
  // Adds or drops the cluster array; a new array is filled with zeros.
  void set_has_cluster(bool has_cluster);

  void push_back(const Eigen::Vector3f& position_m, Rgb8 colour, std::uint8_t cluster = 0);

  Eigen::Vector3f position(std::size_t i) const {
    return {xyz_[3 * i], xyz_[3 * i + 1], xyz_[3 * i + 2]};
  }
  void set_position(std::size_t i, const Eigen::Vector3f& p);
  Rgb8 colour(std::size_t i) const { return {rgb_[3 * i], rgb_[3 * i + 1], rgb_[3 * i + 2]}; }
  void set_colour(std::size_t i, Rgb8 c);
  // Cluster index of point i; 0 when the cloud has no cluster array.
  std::uint8_t cluster(std::size_t i) const { return has_cluster_ ? cluster_[i] : 0; }

  // 3 * size() floats: x0 y0 z0 x1 y1 z1 ...
  std::span<float> xyz() { return xyz_; }
  std::span<const float> xyz() const { return xyz_; }
  // 3 * size() bytes: r0 g0 b0 r1 g1 b1 ...
  std::span<std::uint8_t> rgb() { return rgb_; }
  std::span<const std::uint8_t> rgb() const { return rgb_; }
  // size() bytes when has_cluster(), otherwise empty.
  std::span<std::uint8_t> clusters() { return cluster_; }
  std::span<const std::uint8_t> clusters() const { return cluster_; }

  // Positions as a 3 x N matrix view for Eigen maths.
  Eigen::Map<const Eigen::Matrix3Xf> positions() const {
    return {xyz_.data(), 3, static_cast<Eigen::Index>(size())};
  }

  // Axis-aligned bounds of the finite positions; zero box for a cloud without finite points.
  BoundingBox bounds() const;

  friend bool operator==(const PointCloud&, const PointCloud&) = default;

 private:
  std::vector<float> xyz_;
  std::vector<std::uint8_t> rgb_;
  std::vector<std::uint8_t> cluster_;
  bool has_cluster_ = false;
};

}  // namespace ti::core
