// The articulated tracker's objective (tracker.h, "Correspondences" and "The objective"; internal
// to lib/skeleton: the tracker's fit and its limb search share it): matching the points of Q to
// the posed links' models, the robust costs of the matches and of the model points nothing
// covers, and the rows of the point-to-plane normal equations.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "free_space.h"
#include "occupancy_grid.h"
#include "support_grid.h"
#include "tracker.h"
#include "tracking_model.h"

namespace ti::skeleton {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A point's correspondence: its nearest model point, if any.
struct Match {
  int a = -1;  // index into the posed links; -1: none within reach
  int k = -1;  // model point
  float d2 = 0;
  Eigen::Vector3f rest = Eigen::Vector3f::Zero();  // the point in the link's rest frame
};

// Rows of the Jacobian block of one parameter, as a map from v: a rotation about the joint j
// moves the residual by -(c - j x n) = -[I, -[j]x] v; the root's translation by -n = -[0, I] v.
Eigen::Matrix<double, 3, 6> block_of_rotation(const Eigen::Vector3d& j);

Eigen::Matrix<double, 3, 6> block_of_translation();

inline double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? 0.5 * r * r : delta * (a - 0.5 * delta);
}

// Solves (H + lambda diag(H) + mu I) x = b.
Eigen::VectorXd solve_damped(const Eigen::MatrixXd& h, const Eigen::VectorXd& b, double lambda);

// r v for a rotation r, written out in the order of Eigen's product (so that the sums round
// alike): in the per-point loops the compiler leaves Eigen's product out of line, and the call
// costs more than the product.
[[gnu::always_inline]] inline Eigen::Vector3f rotate(const Eigen::Matrix3f& r,
                                                     const Eigen::Vector3f& v) {
  return r.col(0) * v.x() + (r.col(1) * v.y() + r.col(2) * v.z());
}

// A link's model placed at its pose, for matching world points to it.
struct PosedLink {
  int link;
  Eigen::Matrix3f r_inv;  // world -> rest
  Eigen::Vector3f t_inv;
  Eigen::Matrix3f r;  // rest -> world
  Eigen::Vector3f t;
  Eigen::Vector3f centre, coarse_centre;
  float radius2, coarse_radius2;
  const LinkSurface* surface;
  const float* weight;  // per model point: its reliability weight
};

// The links of `model` with a model, at transforms `t`; only those in `include` when given.
std::vector<PosedLink> pose_links(const TrackingModel& model,
                                  const std::vector<std::vector<float>>& weights,
                                  const std::vector<Eigen::Isometry3d>& t,
                                  const std::vector<bool>* include = nullptr);

// The nearest model point to y: from the fine maps, else from the coarse ones, within reach.
inline Match match_point(const Eigen::Vector3f& y, const std::vector<PosedLink>& links,
                         float reach2) {
  Match m;
  m.d2 = reach2;
  for (int coarse = 0; coarse < 2 && m.a < 0; ++coarse)
    for (int a = 0; a < int(links.size()); ++a) {
      const PosedLink& pl = links[a];
      if ((y - (coarse ? pl.coarse_centre : pl.centre)).squaredNorm() >
          (coarse ? pl.coarse_radius2 : pl.radius2))
        continue;
      const Eigen::Vector3f rest = rotate(pl.r_inv, y) + pl.t_inv;
      const int k = (coarse ? pl.surface->coarse : pl.surface->map).nearest(rest);
      if (k < 0)
        continue;
      const float d2 = (rest - pl.surface->points[k]).squaredNorm();
      if (d2 < m.d2) {
        m = {a, k, d2, rest};
      }
    }
  return m;
}

// Point-to-plane residual of a match.
[[gnu::always_inline]] inline double residual(const Match& m, const std::vector<PosedLink>& links) {
  const LinkSurface& s = *links[m.a].surface;
  return s.normals[m.k].dot(m.rest - s.points[m.k]);
}

// The residual a match is charged for (a magnitude): the point-to-plane residual r, and the part of
// the distance along the plane beyond `slack_m` (0: none), so that points past the edge of a model,
// which a plane alone would explain for nothing, are not free.
[[gnu::always_inline]] inline double charged(const Match& m, double r, double slack_m) {
  if (!(slack_m > 0) || double(m.d2) <= slack_m * slack_m)
    return std::abs(r);  // nothing along the plane beyond the slack
  const double along = std::sqrt(std::max(0.0, double(m.d2) - r * r));
  const double over = std::max(0.0, along - slack_m);
  return std::sqrt(r * r + over * over);
}

// The objective's prices, from the options: a match with charged residual rc costs its model
// point's reliability w times its Huber cost, and the rest of it what an unexplained point costs
// (the Huber cost of the coarse reach); a sampled model point with nothing observed near it
// costs `uncovered`, times its reliability.
struct Costs {
  double delta, unmatched, slack, uncovered, free;
  explicit Costs(const TrackerOptions& o)
      : delta(o.huber_m),
        unmatched(huber(o.model.coarse_reach_m, o.huber_m)),
        slack(o.slack_m),
        uncovered(o.uncovered_fraction * unmatched),
        free(o.free_space_fraction * unmatched) {}

  double charged_cost(const Match& m, const std::vector<PosedLink>& links, double rc) const {
    const double w = links[m.a].weight[m.k];
    return w * huber(rc, delta) + (1 - w) * unmatched;
  }
  // What the point matched by `m` costs (unexplained when m.a < 0).
  double of(const Match& m, const std::vector<PosedLink>& links) const {
    return m.a < 0 ? unmatched : charged_cost(m, links, charged(m, residual(m, links), slack));
  }
  // The weight of a match in the normal equations: reliability times the Huber weight.
  double weight(const Match& m, const std::vector<PosedLink>& links, double rc) const {
    return double(links[m.a].weight[m.k]) * (rc <= delta ? 1.0 : delta / rc);
  }
};

// The row of a point-to-plane residual at world point y with world normal n: v = (y x n, n).
[[gnu::always_inline]] inline Vector6d plane_row(const Eigen::Vector3f& y,
                                                 const Eigen::Vector3d& n) {
  Vector6d v;
  v.head<3>() = y.cast<double>().cross(n);
  v.tail<3>() = n;
  return v;
}

// What the sampled model points of `links` cost where the frame says they should not be: each
// where a view saw through it (`free_space`, when it has views) costs `costs.free`, else each with
// no point of the cloud near it `costs.uncovered`, times its reliability. With `support`, only
// points matched to the model point's own link count as near.
double uncovered_cost(const std::vector<PosedLink>& links, const OccupancyGrid& occupied,
                      const SupportGrid* support, FreeSpace& free_space, const Costs& costs);

// One correspondence pass at a pose: the objective E and, per link, the point-to-plane normal
// equations in world coordinates, S = sum w v v^T and g = sum w r v with v = (y x n, n) for the
// observed point y and the posed model normal n (the Jacobian of any joint's rotation follows
// from v, see block()).
struct ArticulatedTracker::Pass {
  double error = 0;
  std::size_t matched = 0;
  double sum_r2 = 0;
  std::vector<Matrix6d> S;
  std::vector<Vector6d> g;
  std::vector<Eigen::Vector3d> joints;     // posed joint positions
  std::vector<std::int8_t> labels;         // per point of Q
  std::vector<std::uint16_t> model_point;  // per point of Q with a label: its model point
  std::vector<float> residual;             // ... and its point-to-plane residual
  std::vector<Match> matches;              // per point of Q
  std::vector<PosedLink> active;           // the links the matches refer to
};

}  // namespace ti::skeleton
