#include "cloud_quality.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace ti::metrics {

struct NearestNeighbours::Impl {
  // nanoflann's dataset interface over our points.
  struct Points {
    std::vector<Eigen::Vector3f> p;
    std::size_t kdtree_get_point_count() const { return p.size(); }
    float kdtree_get_pt(std::size_t i, std::size_t dim) const { return p[i][int(dim)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Points>, Points, 3>;
  Points points;
  std::unique_ptr<Tree> tree;
};

NearestNeighbours::NearestNeighbours(std::span<const Eigen::Vector3f> points)
    : impl_(std::make_unique<Impl>()) {
  impl_->points.p.assign(points.begin(), points.end());
  if (!impl_->points.p.empty()) {
    impl_->tree = std::make_unique<Impl::Tree>(3, impl_->points,
                                               nanoflann::KDTreeSingleIndexAdaptorParams(10));
    impl_->tree->buildIndex();
  }
}

NearestNeighbours::~NearestNeighbours() = default;
NearestNeighbours::NearestNeighbours(NearestNeighbours&&) noexcept = default;
NearestNeighbours& NearestNeighbours::operator=(NearestNeighbours&&) noexcept = default;

bool NearestNeighbours::empty() const {
  return !impl_->tree;
}

int NearestNeighbours::nearest(const Eigen::Vector3f& q, float* distance2_m2) const {
  if (!impl_->tree)
    return -1;
  std::uint32_t index = 0;
  float d2 = 0;
  if (impl_->tree->knnSearch(q.data(), 1, &index, &d2) == 0)
    return -1;
  if (distance2_m2)
    *distance2_m2 = d2;
  return int(index);
}

double psnr_db(double mse, double peak) {
  if (mse <= 0)
    return std::numeric_limits<double>::infinity();
  return 10 * std::log10(peak * peak / mse);
}

namespace {

struct Finite {
  std::vector<Eigen::Vector3f> positions;
  std::vector<core::Rgb8> colours;
};

Finite finite_points(const core::PointCloud& c) {
  Finite f;
  f.positions.reserve(c.size());
  f.colours.reserve(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.position(i).allFinite()) {
      f.positions.push_back(c.position(i));
      f.colours.push_back(c.colour(i));
    }
  return f;
}

double luma(core::Rgb8 c) {
  return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
}

DirectionalError match(const Finite& from, const Finite& to, const NearestNeighbours& index) {
  DirectionalError e;
  e.points = from.positions.size();
  std::vector<double> distances(e.points);
  double sq = 0, dist = 0, y = 0, rgb = 0;
  for (std::size_t i = 0; i < e.points; ++i) {
    float d2 = 0;
    const int k = index.nearest(from.positions[i], &d2);
    const core::Rgb8 a = from.colours[i], b = to.colours[std::size_t(k)];
    sq += d2;
    distances[i] = std::sqrt(double(d2));
    dist += distances[i];
    const double dy = luma(a) - luma(b);
    y += dy * dy;
    const double dr = a.r - b.r, dg = a.g - b.g, db = a.b - b.b;
    rgb += (dr * dr + dg * dg + db * db) / 3;
  }
  const double n = double(e.points);
  e.geometry_mse_m2 = sq / n;
  e.mean_distance_m = dist / n;
  e.luma_mse = y / n;
  e.rgb_mse = rgb / n;
  // The 95th percentile: the value below which 95 % of the distances lie (nearest rank).
  const std::size_t rank = std::min(e.points - 1, std::size_t(std::ceil(0.95 * n)) - 1);
  std::nth_element(distances.begin(), distances.begin() + std::ptrdiff_t(rank), distances.end());
  e.p95_distance_m = distances[rank];
  e.max_distance_m = *std::max_element(distances.begin(), distances.end());
  return e;
}

}  // namespace

CloudQuality cloud_quality(const core::PointCloud& reference, const core::PointCloud& test,
                           double peak_m) {
  if (!(peak_m >= 0) || !std::isfinite(peak_m))
    throw core::Error(
        "cloud quality: the peak must be 0 (from the reference) or a positive "
        "number of metres");
  const Finite ref = finite_points(reference), tst = finite_points(test);
  if (ref.positions.empty() || tst.positions.empty())
    throw core::Error(std::string("cloud quality: the ") +
                      (ref.positions.empty() ? "reference" : "test") +
                      " cloud has no finite point");
  CloudQuality q;
  if (peak_m > 0) {
    q.peak_m = peak_m;
  } else {
    Eigen::Vector3f lo = ref.positions[0], hi = lo;
    for (const Eigen::Vector3f& p : ref.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    q.peak_m = double((hi - lo).maxCoeff());
    if (!(q.peak_m > 0))
      q.peak_m = 1;  // a single point (or all in one place): a metre
  }
  const NearestNeighbours ref_index(ref.positions), test_index(tst.positions);
  q.test_to_reference = match(tst, ref, ref_index);
  q.reference_to_test = match(ref, tst, test_index);
  const DirectionalError& a = q.test_to_reference;
  const DirectionalError& b = q.reference_to_test;
  q.d1_psnr_db = psnr_db(std::max(a.geometry_mse_m2, b.geometry_mse_m2), std::sqrt(3.0) * q.peak_m);
  q.luma_psnr_db = psnr_db(std::max(a.luma_mse, b.luma_mse), 255);
  q.rgb_psnr_db = psnr_db(std::max(a.rgb_mse, b.rgb_mse), 255);
  return q;
}

}  // namespace ti::metrics
