#include "point_cloud.h"

#include <cmath>
#include <limits>

namespace ti::core {

PointCloud::PointCloud(std::size_t n, bool with_cluster)
    : xyz_(3 * n, 0.0f), rgb_(3 * n, 0), has_cluster_(with_cluster) {
  if (with_cluster)
    cluster_.assign(n, 0);
}

void PointCloud::reserve(std::size_t n) {
  xyz_.reserve(3 * n);
  rgb_.reserve(3 * n);
  if (has_cluster_)
    cluster_.reserve(n);
}

void PointCloud::resize(std::size_t n) {
  xyz_.resize(3 * n, 0.0f);
  rgb_.resize(3 * n, 0);
  if (has_cluster_)
    cluster_.resize(n, 0);
}

void PointCloud::clear() {
  xyz_.clear();
  rgb_.clear();
  cluster_.clear();
}

void PointCloud::set_has_cluster(bool has_cluster) {
  has_cluster_ = has_cluster;
  if (has_cluster)
    cluster_.assign(size(), 0);
  else
    cluster_.clear();
}

void PointCloud::push_back(const Eigen::Vector3f& position_m, Rgb8 colour, std::uint8_t cluster) {
  xyz_.insert(xyz_.end(), {position_m.x(), position_m.y(), position_m.z()});
  rgb_.insert(rgb_.end(), {colour.r, colour.g, colour.b});
  if (has_cluster_)
    cluster_.push_back(cluster);
}

void PointCloud::set_position(std::size_t i, const Eigen::Vector3f& p) {
  xyz_[3 * i] = p.x();
  xyz_[3 * i + 1] = p.y();
  xyz_[3 * i + 2] = p.z();
}

void PointCloud::set_colour(std::size_t i, Rgb8 c) {
  rgb_[3 * i] = c.r;
  rgb_[3 * i + 1] = c.g;
  rgb_[3 * i + 2] = c.b;
}

BoundingBox PointCloud::bounds() const {
  // Without branches (a point that is not finite counts as +inf for the minimum and -inf for
  // the maximum), so that the loop runs several points at a time.
  constexpr float inf = std::numeric_limits<float>::infinity();
  float lo[3] = {inf, inf, inf}, hi[3] = {-inf, -inf, -inf};
  const float* xyz = xyz_.data();
  for (std::size_t i = 0; i < size(); ++i) {
    const float x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    // x - x is 0 for a finite x, NaN for an infinite or NaN one.
    const bool finite = (x - x) + (y - y) + (z - z) == 0;
    lo[0] = std::min(lo[0], finite ? x : inf);
    lo[1] = std::min(lo[1], finite ? y : inf);
    lo[2] = std::min(lo[2], finite ? z : inf);
    hi[0] = std::max(hi[0], finite ? x : -inf);
    hi[1] = std::max(hi[1], finite ? y : -inf);
    hi[2] = std::max(hi[2], finite ? z : -inf);
  }
  if (!(lo[0] <= hi[0]))
    return {};
  return {Eigen::Vector3f(lo[0], lo[1], lo[2]), Eigen::Vector3f(hi[0], hi[1], hi[2])};
}

}  // namespace ti::core
