#include "tracking_costs.h"

#include <Eigen/Cholesky>

namespace ti::skeleton {

Eigen::Matrix<double, 3, 6> block_of_rotation(const Eigen::Vector3d& j) {
  Eigen::Matrix<double, 3, 6> a;
  a.leftCols<3>().setIdentity();
  Eigen::Matrix3d skew;
  skew << 0, -j.z(), j.y(), j.z(), 0, -j.x(), -j.y(), j.x(), 0;
  a.rightCols<3>() = -skew;
  return a;
}

Eigen::Matrix<double, 3, 6> block_of_translation() {
  Eigen::Matrix<double, 3, 6> a = Eigen::Matrix<double, 3, 6>::Zero();
  a.rightCols<3>().setIdentity();
  return a;
}

Eigen::VectorXd solve_damped(const Eigen::MatrixXd& h, const Eigen::VectorXd& b, double lambda) {
  Eigen::MatrixXd a = h;
  const double mu = 1e-6 * std::max(h.trace() / double(h.rows()), 1e-12);
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    a(i, i) += lambda * h(i, i) + mu;
  return a.ldlt().solve(b);
}

std::vector<PosedLink> pose_links(const TrackingModel& model,
                                  const std::vector<std::vector<float>>& weights,
                                  const std::vector<Eigen::Isometry3d>& t,
                                  const std::vector<bool>* include) {
  std::vector<PosedLink> out;
  for (std::size_t l = 0; l < model.links.size(); ++l) {
    const LinkSurface& s = model.links[l];
    if (s.points.empty() || (include && !(*include)[l]))
      continue;
    const Eigen::Isometry3f tf = t[l].cast<float>();
    const Eigen::Matrix3f r_inv = tf.linear().transpose();
    out.push_back({int(l), r_inv, -(r_inv * tf.translation()), tf.linear(), tf.translation(),
                   tf * s.map.centre(), tf * s.coarse.centre(), s.map.radius() * s.map.radius(),
                   s.coarse.radius() * s.coarse.radius(), &s, weights[l].data()});
  }
  return out;
}

double uncovered_cost(const std::vector<PosedLink>& links, const OccupancyGrid& occupied,
                      const SupportGrid* support, FreeSpace& free_space, const Costs& costs) {
  const bool use_free = costs.free > 0 && free_space.has_views();
  if (!(costs.uncovered > 0) && !use_free)
    return 0;
  double e = 0;
  for (const PosedLink& pl : links)
    for (const std::uint32_t k : pl.surface->sample) {
      const Eigen::Vector3f p = rotate(pl.r, pl.surface->points[k]) + pl.t;
      if (use_free && free_space.free(p))
        e += costs.free * double(pl.weight[k]);
      else if (support ? !support->supported(p, pl.link) : !occupied.near(p))
        e += costs.uncovered * double(pl.weight[k]);
    }
  return e;
}

}  // namespace ti::skeleton
