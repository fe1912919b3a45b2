#include "tracker.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/cpu_time.h"
#include "core/error.h"
#include "morton.h"

namespace ti::skeleton {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

const char* state_name(TrackState state) {
  switch (state) {
    case TrackState::kTracking:
      return "tracking";
    case TrackState::kLost:
      return "lost";
    case TrackState::kRecovered:
      return "recovered";
  }
  return "unknown";
}

namespace {

// A point's correspondence: its nearest model point, if any.
struct Match {
  int a = -1;  // index into the posed links; -1: none within reach
  int k = -1;  // model point
  float d2 = 0;
  Eigen::Vector3f rest = Eigen::Vector3f::Zero();  // the point in the link's rest frame
};

}  // namespace

namespace {

// Rows of the Jacobian block of one parameter, as a map from v: a rotation about the joint j
// moves the residual by -(c - j x n) = -[I, -[j]x] v; the root's translation by -n = -[0, I] v.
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

double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? 0.5 * r * r : delta * (a - 0.5 * delta);
}

// Solves (H + lambda diag(H) + mu I) x = b.
Eigen::VectorXd solve_damped(const Eigen::MatrixXd& h, const Eigen::VectorXd& b, double lambda) {
  Eigen::MatrixXd a = h;
  const double mu = 1e-6 * std::max(h.trace() / double(h.rows()), 1e-12);
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    a(i, i) += lambda * h(i, i) + mu;
  return a.ldlt().solve(b);
}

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
                                  const std::vector<bool>* include = nullptr) {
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

// The nearest model point to y: from the fine maps, else from the coarse ones, within reach.
Match match_point(const Eigen::Vector3f& y, const std::vector<PosedLink>& links, float reach2) {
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

}  // namespace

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

ArticulatedTracker::ArticulatedTracker(core::Skeleton skeleton, TrackerOptions options)
    : skeleton_(std::move(skeleton)), options_(options) {
  skeleton_.validate();
  if (skeleton_.size() > 127)
    throw core::Error("tracker: " + std::to_string(skeleton_.size()) +
                      " links; at most 127 are supported");
  if (!(options_.voxel_m > 0) || !(options_.huber_m > 0) || options_.hierarchical_iterations < 0 ||
      options_.global_iterations < 0 || options_.global_max_rejections < 0 ||
      options_.recovery_turns < 1 || options_.limb_directions < 1 ||
      !(options_.min_voxel_fraction >= 0 && options_.min_voxel_fraction < 1) ||
      !(options_.min_matched_fraction >= 0 && options_.min_matched_fraction <= 1) ||
      !(options_.relative_matched >= 0 && options_.relative_matched <= 1) ||
      !(options_.max_rms_m > 0) || !(options_.relative_rms > 0) || !(options_.min_rms_m >= 0) ||
      !(options_.slack_m >= 0) || options_.limb_candidates < 1 ||
      options_.limb_refine_iterations < 0 ||
      !(options_.reliability_rate >= 0 && options_.reliability_rate <= 1) ||
      !(options_.reliability_quantile >= 0 && options_.reliability_quantile <= 1) ||
      !(options_.reliability_deadzone_m >= 0) || !(options_.reliability_scale_m > 0) ||
      !(options_.reliability_support >= 0) ||
      !(options_.torso_max_angle_deg >= 0 && options_.torso_max_angle_deg <= 180) ||
      !(options_.uncovered_fraction >= 0 && options_.uncovered_fraction <= 1) ||
      !(options_.free_space_fraction >= 0 && options_.free_space_fraction <= 1) ||
      options_.refine_interval < 0 || !(options_.refine_voxel_m > 0) ||
      !(options_.refine_radius_m > 0) || !(options_.refine_max_count >= 1))
    throw core::Error(
        "tracker: invalid options (voxel, Huber, RMS limits and reliability scale must be "
        "positive, slack, dead zone, iterations and counts not negative, the fractions and rates "
        "in [0, 1], the torso limit in [0, 180] degrees)");
  if (options_.measure_radii)
    check_radius_options(options_.radii);
  check_free_space_options(options_.free_space);
  const int n = skeleton_.size();
  depth_.assign(std::size_t(n), 0);
  chain_.resize(std::size_t(n));
  for (int l = 0; l < n; ++l) {
    const int p = skeleton_.links[l].parent;
    if (p >= 0) {
      depth_[l] = depth_[p] + 1;
      chain_[l] = chain_[p];
    }
    chain_[l].push_back(l);
    max_depth_ = std::max(max_depth_, depth_[l]);
  }
  subtree_.resize(std::size_t(n));
  std::vector<int> children(std::size_t(n), 0);
  for (int l = 0; l < n; ++l) {
    for (int a : chain_[l])
      subtree_[a].push_back(l);
    if (skeleton_.links[l].parent >= 0)
      ++children[skeleton_.links[l].parent];
  }
  // A limb: a link below a branching link whose subtree is a chain.
  for (int l = 1; l < n; ++l) {
    const int p = skeleton_.links[l].parent;
    bool chain = true;
    for (int d : subtree_[l])
      chain = chain && children[d] <= 1;
    if (children[p] >= 2 && chain)
      for (int d : subtree_[l])
        limbs_.push_back(d);  // the chain's links, top first
  }
  // The torso: links below the root that are in no limb (spine, chest).
  for (int l = 1; l < n; ++l) {
    if (std::find(limbs_.begin(), limbs_.end(), l) == limbs_.end())
      torso_.push_back(l);
  }

  // Directions a limb is tried in: a Fibonacci lattice on the sphere.
  const int nd = options_.limb_directions;
  for (int k = 0; k < nd; ++k) {
    const double z = 1 - (2 * k + 1) / double(nd);
    const double phi = k * std::numbers::pi * (3 - std::sqrt(5.0));
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    directions_.emplace_back(r * std::cos(phi), z, r * std::sin(phi));
  }
}

void ArticulatedTracker::initialise(const core::PointCloud& cloud, const core::Pose& pose,
                                    double t_s) {
  const std::vector<Eigen::Isometry3d> transforms = core::forward_kinematics(skeleton_, pose);
  if (options_.measure_radii) {
    // Segmented as the model will be.
    core::Skeleton measured =
        measure_radii(cloud, skeleton_, transforms, options_.radii, options_.model.segmentation)
            .skeleton;
    model_ = build_tracking_model(cloud, measured, transforms, options_.model);
    skeleton_ = std::move(measured);  // only once the model could be built
  } else {
    model_ = build_tracking_model(cloud, skeleton_, transforms, options_.model);
  }
  weights_.resize(model_->links.size());
  excess_.resize(model_->links.size());
  for (std::size_t l = 0; l < model_->links.size(); ++l) {
    weights_[l].assign(model_->links[l].points.size(), 1.0f);
    excess_[l].assign(model_->links[l].points.size(), 0.0f);
  }
  // How many points of Q each link holds in the first frame (for the limb search).
  make_q(cloud);
  Pass pass;
  run_pass(pose, pass, false);
  expected_.assign(std::size_t(skeleton_.size()), 0);
  for (const std::int8_t l : pass.labels)
    if (l >= 0)
      expected_[l] += 1;
  const std::size_t q_size = q_.size();
  matched_mean_ = q_size ? double(pass.matched) / double(q_size) : 1;
  // The model was made from this very frame, so its residuals are lower than any later frame's
  // can be: the running mean starts no lower than the depth noise of a good fit.
  rms_mean_ = std::max(options_.min_rms_m,
                       pass.matched ? std::sqrt(pass.sum_r2 / double(pass.matched)) : 0);
  good_ = {pose, t_s};
  reference_ = pose;
  observed_.assign(model_->links.size(), {});
  good_frames_ = 0;
  have_previous_ = false;
  state_ = TrackState::kTracking;
  q_labels_.clear();
}

void ArticulatedTracker::run_pass(const core::Pose& pose, Pass& out, bool accumulate) {
  const int links = skeleton_.size();
  const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(skeleton_, pose);
  out.joints = core::joint_positions(skeleton_, t);
  out.error = 0;
  out.matched = 0;
  out.sum_r2 = 0;
  out.S.assign(std::size_t(links), Matrix6d::Zero());
  out.g.assign(std::size_t(links), Vector6d::Zero());
  const std::vector<Eigen::Vector3f>& q = q_;
  out.labels.assign(q.size(), -1);
  out.model_point.resize(q.size());
  out.residual.resize(q.size());

  out.active = pose_links(*model_, weights_, t);
  const std::vector<PosedLink>& active = out.active;
  const auto fine2 = float(options_.model.reach_m * options_.model.reach_m);
  const auto reach2 = float(std::pow(options_.model.coarse_reach_m, 2));
  const Costs costs(options_);
  // Matched in Morton order, for the caches (each match is independent of the others), then
  // summed in the order of Q, so that the sums do not depend on the order of the matching.
  out.matches.resize(q.size());
  for (const std::uint32_t i : q_order_)
    out.matches[i] = match_point(q[i], active, reach2);
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Match& m = out.matches[i];
    if (m.a < 0) {
      out.error += costs.unmatched;
      continue;
    }
    const double r = residual(m, active);
    out.error += costs.charged_cost(m, active, charged(m, r, costs.slack));
    if (m.d2 <= fine2) {
      out.sum_r2 += r * r;
      ++out.matched;
      out.labels[i] = std::int8_t(active[m.a].link);
      out.model_point[i] = std::uint16_t(m.k);
      out.residual[i] = float(r);
    }
  }
  if (options_.exclusive_support) {
    for (std::size_t i = 0; i < q.size(); ++i)
      support_.mark(i, out.labels[i]);
    out.error += uncovered_cost(active, occupied_, &support_, free_space_, costs);
    for (std::size_t i = 0; i < q.size(); ++i)
      support_.clear(i);
  } else {
    out.error += uncovered_cost(active, occupied_, nullptr, free_space_, costs);
  }
  if (accumulate)
    sum_pass(out);
}

void ArticulatedTracker::sum_pass(Pass& out) const {
  const std::vector<PosedLink>& active = out.active;
  const Costs costs(options_);
  const std::vector<Eigen::Vector3f>& q = q_;
  out.S.assign(std::size_t(skeleton_.size()), Matrix6d::Zero());
  out.g.assign(std::size_t(skeleton_.size()), Vector6d::Zero());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Match& m = out.matches[i];
    if (m.a < 0)
      continue;
    const PosedLink& ac = active[m.a];
    const double r = residual(m, active);
    const double w = costs.weight(m, active, charged(m, r, costs.slack));
    const Vector6d v = plane_row(q[i], rotate(ac.r, ac.surface->normals[m.k]).cast<double>());
    out.S[ac.link].selfadjointView<Eigen::Upper>().rankUpdate(v, w);
    out.g[ac.link] += (w * r) * v;
  }
  for (Matrix6d& s : out.S)
    s.triangularView<Eigen::StrictlyLower>() = s.transpose();
}

core::Pose ArticulatedTracker::apply_step(const core::Pose& pose,
                                          const Eigen::VectorXd& step) const {
  const std::vector<Eigen::Quaterniond> global = core::global_rotations(skeleton_, pose);
  core::Pose out = pose;
  out.root_position_m += step.head<3>();
  for (int l = 0; l < skeleton_.size(); ++l) {
    Eigen::Vector3d w = step.segment<3>(3 + 3 * l);
    const double angle = w.norm();
    if (!(angle > 0))
      continue;
    if (angle > 0.5)  // Levenberg-Marquardt rejects what a linearisation cannot promise
      w *= 0.5 / angle;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(w.norm(), w.normalized()));
    const int p = skeleton_.links[l].parent;
    const Eigen::Quaterniond local_q = p < 0 ? q : global[p].conjugate() * q * global[p];
    out.local_rotations[l] = (local_q * pose.local_rotations[l]).normalized();
  }
  limit_torso(out);
  return out;
}

void ArticulatedTracker::limit_torso(core::Pose& pose) const {
  if (!(options_.torso_max_angle_deg > 0) || reference_.local_rotations.empty())
    return;
  const double limit = options_.torso_max_angle_deg * std::numbers::pi / 180;
  for (int l : torso_) {
    const Eigen::Quaterniond& ref = reference_.local_rotations[l];
    Eigen::Quaterniond& q = pose.local_rotations[l];
    const double angle = ref.angularDistance(q);
    if (angle > limit)
      q = ref.slerp(limit / angle, q).normalized();
  }
}

void ArticulatedTracker::fit(core::Pose& pose, Pass& pass, FrameStats& stats, int global_iterations,
                             bool hierarchical) {
  const int links = skeleton_.size();
  const int dims = 3 + 3 * links;
  Pass trial;
  auto try_step = [&](const Eigen::VectorXd& step) {
    const core::Pose candidate = apply_step(pose, step);
    const double t0 = core::thread_cpu_ms();
    run_pass(candidate, trial, false);  // summed only if kept
    stats.correspondence_ms += core::thread_cpu_ms() - t0;
    ++stats.passes;
    if (trial.error <= pass.error) {
      const bool better = trial.error < pass.error;
      pose = candidate;
      std::swap(pass, trial);
      sum_pass(pass);
      stats.errors.push_back(pass.error);
      return better;
    }
    ++stats.rejected_steps;
    return false;
  };

  if (hierarchical) {
    const double t0 = core::thread_cpu_ms();
    std::vector<Matrix6d> sub_s(static_cast<std::size_t>(links));
    std::vector<Vector6d> sub_g(static_cast<std::size_t>(links));
    for (int level = 0; level <= max_depth_; ++level) {
      for (int it = 0; it < options_.hierarchical_iterations; ++it) {
        // Subtree sums: children follow their parents, so walk backwards.
        for (int l = 0; l < links; ++l) {
          sub_s[l] = pass.S[l];
          sub_g[l] = pass.g[l];
        }
        for (int l = links - 1; l > 0; --l) {
          sub_s[skeleton_.links[l].parent] += sub_s[l];
          sub_g[skeleton_.links[l].parent] += sub_g[l];
        }
        Eigen::VectorXd step = Eigen::VectorXd::Zero(dims);
        bool any = false;
        for (int l = 0; l < links; ++l) {
          if (depth_[l] != level || sub_s[l].trace() <= 0)
            continue;
          any = true;
          const Eigen::Matrix<double, 3, 6> a = block_of_rotation(pass.joints[l]);
          if (l == 0) {
            Eigen::Matrix<double, 6, 6> a6;
            a6.topRows<3>() = block_of_translation();
            a6.bottomRows<3>() = a;
            const Eigen::VectorXd x =
                solve_damped(a6 * sub_s[l] * a6.transpose(), a6 * sub_g[l], 1e-3);
            step.head<3>() = x.head<3>();
            step.segment<3>(3) = x.tail<3>();
          } else {
            step.segment<3>(3 + 3 * l) =
                solve_damped(a * sub_s[l] * a.transpose(), a * sub_g[l], 1e-3);
          }
        }
        if (!any || !try_step(step))
          break;
      }
    }
    stats.hierarchical_ms += core::thread_cpu_ms() - t0;
  }

  const double t0 = core::thread_cpu_ms();
  double lambda = 1e-4;
  Eigen::MatrixXd h(dims, dims);
  Eigen::VectorXd b(dims);
  bool stale = true;
  int rejected = 0;  // in a row
  const Eigen::Matrix<double, 3, 6> at = block_of_translation();
  for (int it = 0; it < global_iterations; ++it) {
    if (stale) {
      h.setZero();
      b.setZero();
      for (int l = 0; l < links; ++l) {
        if (pass.S[l].trace() <= 0)
          continue;
        const std::vector<int>& chain = chain_[l];
        // Parameter blocks that move link l: the translation and the rotations of its chain.
        std::vector<std::pair<int, Eigen::Matrix<double, 3, 6>>> blocks;
        blocks.emplace_back(0, at);
        for (int a : chain)
          blocks.emplace_back(3 + 3 * a, block_of_rotation(pass.joints[a]));
        for (const auto& [ia, aa] : blocks) {
          const Eigen::Matrix<double, 3, 6> as = aa * pass.S[l];
          b.segment<3>(ia) += aa * pass.g[l];
          for (const auto& [ib, ab] : blocks)
            h.block<3, 3>(ia, ib) += as * ab.transpose();
        }
      }
      stale = false;
    }
    const Eigen::VectorXd step = solve_damped(h, b, lambda);
    if (!step.allFinite())
      break;
    const double before = pass.error;
    if (try_step(step)) {
      stale = true;
      rejected = 0;
      lambda = std::max(lambda / 3, 1e-7);
      if (before - pass.error < 1e-6 * before)
        break;
    } else {
      lambda *= 8;
      if (lambda > 1e3 || ++rejected == options_.global_max_rejections)
        break;
    }
  }
  stats.global_ms += core::thread_cpu_ms() - t0;
}

std::vector<double> ArticulatedTracker::fit_from(core::Pose& pose, Pass& pass, FrameStats& stats) {
  FrameStats own;
  const double t0 = core::thread_cpu_ms();
  run_pass(pose, pass, true);
  own.correspondence_ms = core::thread_cpu_ms() - t0;
  own.errors.push_back(pass.error);
  fit(pose, pass, own, options_.global_iterations, true);
  stats.passes += own.passes + 1;
  stats.rejected_steps += own.rejected_steps;
  stats.correspondence_ms += own.correspondence_ms;
  return std::move(own.errors);
}

void ArticulatedTracker::search_limbs(core::Pose& pose, Pass& pass, FrameStats& stats) {
  const double t_start = core::thread_cpu_ms();
  const std::vector<Eigen::Vector3f>& q = q_;
  const auto reach2 = float(std::pow(options_.model.coarse_reach_m, 2));
  const auto fine2 = float(options_.model.reach_m * options_.model.reach_m);
  const Costs costs(options_);
  std::vector<bool> searched(std::size_t(skeleton_.size()), false);
  for (int limb : limbs_) {
    if (skeleton_.links[limb].parent >= 0 && searched[skeleton_.links[limb].parent])
      continue;  // its parent was searched for, it with it
    const std::vector<int>& links = subtree_[limb];
    std::vector<bool> in(std::size_t(skeleton_.size()), false);
    for (int l : links)
      in[l] = true;
    double expected = 0, support = 0, reach = 0, radius = 0;
    for (int l : links) {
      expected += expected_[l];
      reach += skeleton_.links[l].length_m();
      radius = std::max(radius, skeleton_.links[l].radius_m);
    }
    for (const std::int8_t l : pass.labels)
      support += l >= 0 && in[l];
    if (expected < 20 || support >= options_.limb_support * expected)
      continue;
    const Eigen::Vector3f joint = pass.joints[limb].cast<float>();
    const auto near2 = float(std::pow(reach + radius + options_.model.reach_m, 2));
    // The points within the limb's reach, and what each costs explained by the other links:
    // the objective over them is what a place of the limb changes.
    const std::vector<Eigen::Isometry3d> t_now = core::forward_kinematics(skeleton_, pose);
    std::vector<bool> out(in.size());
    for (std::size_t l = 0; l < in.size(); ++l)
      out[l] = !in[l];
    const std::vector<PosedLink> others = pose_links(*model_, weights_, t_now, &out);
    std::vector<std::uint32_t> local;
    std::vector<double> other_cost;
    std::size_t unexplained = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      if ((q[i] - joint).squaredNorm() > near2)
        continue;
      const Match m = match_point(q[i], others, reach2);
      local.push_back(std::uint32_t(i));
      other_cost.push_back(costs.of(m, others));
      unexplained += pass.labels[i] < 0 || in[pass.labels[i]];
    }
    if (double(unexplained) < 0.3 * expected)
      continue;  // the limb is hidden or gone: nothing to find
    ++stats.limbs_searched;
    searched[limb] = true;
    std::vector<bool> top_only(in.size(), false);
    top_only[limb] = true;
    auto local_error = [&](const core::Pose& p, const std::vector<bool>& which) {
      const std::vector<PosedLink> mine =
          pose_links(*model_, weights_, core::forward_kinematics(skeleton_, p), &which);
      double e = 0;
      const bool exclusive = options_.exclusive_support;
      for (std::size_t j = 0; j < local.size(); ++j) {
        const Match m = match_point(q[local[j]], mine, reach2);
        const double c = costs.of(m, mine);
        e += std::min(other_cost[j], c);
        if (exclusive && c < other_cost[j] && m.a >= 0 && m.d2 <= fine2)
          support_.mark(local[j], mine[m.a].link);
      }
      e += uncovered_cost(mine, occupied_, exclusive ? &support_ : nullptr, free_space_, costs);
      if (exclusive)
        for (const std::uint32_t i : local)
          support_.clear(i);
      return e;
    };

    const std::vector<Eigen::Quaterniond> global = core::global_rotations(skeleton_, pose);
    const int child = links.size() > 1 ? links[1] : -1;
    const double current = local_error(pose, in);
    using Scored = std::vector<std::pair<double, core::Pose>>;  // the few lowest, ascending
    const auto capacity = std::size_t(std::max(3, options_.limb_candidates));
    auto keep = [&](Scored& list, double e, double limit, const core::Pose& p) {
      if (e >= limit || (list.size() == capacity && e >= list.back().first))
        return;
      if (list.size() == capacity)
        list.pop_back();
      list.insert(std::upper_bound(list.begin(), list.end(), e,
                                   [](double v, const auto& b) { return v < b.first; }),
                  {e, p});
    };
    Scored best, best_top;
    // The link swung to `d`, keeping its twist, in a pose whose global rotations are `g`.
    auto swung = [&](const core::Pose& from, const std::vector<Eigen::Quaterniond>& g, int link,
                     const Eigen::Vector3d& d) {
      core::Pose p = from;
      const Eigen::Vector3d a = g[link] * skeleton_.links[link].axis_rest();
      const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(a, d);
      const int up = skeleton_.links[link].parent;
      p.local_rotations[link] = (g[up].conjugate() * swing * g[link]).normalized();
      return p;
    };
    // Stage 1: the limb's first link in every direction, the rest of the limb as it is or
    // straightened, scored over the whole limb; and scored by the first link alone (so that a
    // wrongly bent knee or elbow does not hide the right direction).
    for (const Eigen::Vector3d& d : directions_) {
      core::Pose p = swung(pose, global, limb, d);
      keep(best, local_error(p, in), current, p);
      if (child < 0)
        continue;
      keep(best_top, local_error(p, top_only), std::numeric_limits<double>::infinity(), p);
      p.local_rotations[child] = Eigen::Quaterniond::Identity();
      keep(best, local_error(p, in), current, p);
    }
    if (child >= 0) {
      // Stage 2: from each of the best places, the next link in every direction too.
      Scored seeds = best;
      seeds.insert(seeds.end(), best_top.begin(), best_top.end());
      for (const auto& [e, p1] : seeds) {
        const std::vector<Eigen::Quaterniond> g1 = core::global_rotations(skeleton_, p1);
        for (const Eigen::Vector3d& d : directions_) {
          const core::Pose p = swung(p1, g1, child, d);
          keep(best, local_error(p, in), current, p);
        }
      }
    }
    // Each place refined on its own: Gauss-Newton over the limb's rotations, from the points
    // within its reach that it explains better than the other links do.
    std::vector<int> slot(in.size(), -1);  // per link: its place among the limb's
    for (std::size_t k = 0; k < links.size(); ++k)
      slot[links[k]] = int(k);
    auto refine = [&](core::Pose& p, double& e) {
      for (int it = 0; it < options_.limb_refine_iterations; ++it) {
        const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(skeleton_, p);
        const std::vector<Eigen::Vector3d> joints = core::joint_positions(skeleton_, t);
        const std::vector<PosedLink> mine = pose_links(*model_, weights_, t, &in);
        std::vector<Matrix6d> S(links.size(), Matrix6d::Zero());
        std::vector<Vector6d> g(links.size(), Vector6d::Zero());
        for (std::size_t j = 0; j < local.size(); ++j) {
          const Eigen::Vector3f& y = q[local[j]];
          const Match m = match_point(y, mine, reach2);
          if (m.a < 0)
            continue;
          const double r = residual(m, mine);
          const double rc = charged(m, r, costs.slack);
          if (costs.charged_cost(m, mine, rc) >= other_cost[j])
            continue;
          const PosedLink& pl = mine[m.a];
          const double w = costs.weight(m, mine, rc);
          const Vector6d v = plane_row(y, rotate(pl.r, pl.surface->normals[m.k]).cast<double>());
          S[slot[pl.link]] += w * v * v.transpose();
          g[slot[pl.link]] += (w * r) * v;
        }
        const int dims = 3 * int(links.size());
        Eigen::MatrixXd h = Eigen::MatrixXd::Zero(dims, dims);
        Eigen::VectorXd b = Eigen::VectorXd::Zero(dims);
        for (std::size_t k = 0; k < links.size(); ++k) {
          // The limb's links that move link k: its ancestors within the limb, and itself.
          std::vector<std::pair<int, Eigen::Matrix<double, 3, 6>>> blocks;
          for (int a : chain_[links[k]])
            if (in[a])
              blocks.emplace_back(3 * slot[a], block_of_rotation(joints[a]));
          for (const auto& [ia, aa] : blocks) {
            b.segment<3>(ia) += aa * g[k];
            for (const auto& [ib, ab] : blocks)
              h.block<3, 3>(ia, ib) += aa * S[k] * ab.transpose();
          }
        }
        if (!(h.trace() > 0))
          break;
        const Eigen::VectorXd x = solve_damped(h, b, 1e-2);
        Eigen::VectorXd step = Eigen::VectorXd::Zero(3 + 3 * skeleton_.size());
        for (std::size_t k = 0; k < links.size(); ++k)
          step.segment<3>(3 + 3 * links[k]) = x.segment<3>(3 * std::ptrdiff_t(k));
        if (!step.allFinite())
          break;
        const core::Pose next = apply_step(p, step);
        const double e_next = local_error(next, in);
        if (!(e_next < e))
          break;
        p = next;
        e = e_next;
      }
    };
    if (options_.limb_refine_iterations > 0) {
      for (auto& [e, p] : best)
        refine(p, e);
      std::sort(best.begin(), best.end(),
                [](const auto& a, const auto& b) { return a.first < b.first; });
    }
    if (best.size() > 3)
      best.resize(3);
    // Refine the best places and keep one only when the whole objective falls.
    for (auto& [e, candidate] : best) {
      Pass trial;
      fit_from(candidate, trial, stats);
      if (trial.error < pass.error) {
        ++stats.limbs_found;
        pose = candidate;
        std::swap(pass, trial);
        stats.errors.push_back(pass.error);
      }
    }
  }
  stats.limb_search_ms += core::thread_cpu_ms() - t_start;
}

void ArticulatedTracker::update_reliability(const Pass& pass) {
  const int links = skeleton_.size();
  // Per link, the reference level of this frame's residuals: a low quantile of their magnitudes,
  // so that a link whose whole fit is off (all its residuals up) blames no point of its own.
  std::vector<std::vector<float>> size(static_cast<std::size_t>(links));
  for (std::size_t i = 0; i < pass.labels.size(); ++i)
    if (pass.labels[i] >= 0)
      size[pass.labels[i]].push_back(std::abs(pass.residual[i]));
  std::vector<float> reference(std::size_t(links), 0);
  for (int l = 0; l < links; ++l) {
    std::vector<float>& v = size[l];
    if (v.size() < 8 || double(v.size()) < options_.reliability_support * expected_[l]) {
      reference[l] = std::numeric_limits<float>::infinity();  // too few to judge
      continue;
    }
    auto at = v.begin() + std::ptrdiff_t(double(v.size() - 1) * options_.reliability_quantile);
    std::nth_element(v.begin(), at, v.end());
    reference[l] = *at;
  }
  const auto rate = float(options_.reliability_rate);
  const auto scale2 = float(options_.reliability_scale_m * options_.reliability_scale_m);
  const auto deadzone = float(options_.reliability_deadzone_m);
  for (std::size_t i = 0; i < pass.labels.size(); ++i) {
    const int l = pass.labels[i];
    if (l < 0 || !std::isfinite(reference[l]))
      continue;
    const std::uint16_t k = pass.model_point[i];
    const float over = std::max(0.0f, std::abs(pass.residual[i]) - reference[l] - deadzone);
    const float excess = over * over;
    float& e = excess_[l][k];
    e += rate * (excess - e);
    weights_[l][k] = 1 / (1 + e / scale2);
  }
}

void ArticulatedTracker::accumulate(const core::PointCloud& cloud, const core::Pose& pose) {
  const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(skeleton_, pose);
  std::vector<Eigen::Isometry3f> inverse;
  for (const Eigen::Isometry3d& tl : t)
    inverse.push_back(tl.inverse().cast<float>());
  const auto inv_voxel = float(1 / options_.refine_voxel_m);
  const auto max_count = float(options_.refine_max_count);
  const std::vector<std::uint32_t>& voxel = subsampler_.voxel_of_point();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (voxel[i] >= q_index_.size() || q_index_[voxel[i]] < 0)
      continue;
    const int l = q_labels_[std::size_t(q_index_[voxel[i]])];
    if (l < 0)
      continue;
    const Eigen::Vector3f rest = inverse[std::size_t(l)] * cloud.position(i);
    const Eigen::Vector3f c = (rest * inv_voxel).array().floor();
    // 21 bits per axis, offset so that +-10 km fit; a rest frame is metres across.
    const auto key = (std::uint64_t(std::int64_t(c.x()) + (1 << 20)) << 42) |
                     (std::uint64_t(std::int64_t(c.y()) + (1 << 20)) << 21) |
                     std::uint64_t(std::int64_t(c.z()) + (1 << 20));
    Observed& o = observed_[std::size_t(l)][key];
    o.sum += rest;
    o.count += 1;
    if (o.count > max_count) {
      o.sum *= 0.5f;
      o.count *= 0.5f;
    }
  }
}

void ArticulatedTracker::refine_model(const core::Pose& pose) {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> counts;
  bool changed = false;
  for (std::size_t l = 0; l < observed_.size(); ++l) {
    if (model_->links[l].points.empty())
      continue;
    points.clear();
    counts.clear();
    for (const auto& [key, o] : observed_[l]) {
      points.push_back(o.sum / o.count);
      counts.push_back(o.count);
    }
    changed = refine_link_surface(model_->links[l], points, counts, options_.model,
                                  options_.refine_radius_m, 3) ||
              changed;
  }
  if (!changed)
    return;
  model_->points = 0;
  for (const LinkSurface& s : model_->links)
    model_->points += s.points.size();
  // The new model fits this frame differently: the loss checks start again from its fit.
  Pass pass;
  run_pass(pose, pass, false);
  if (!q_.empty() && pass.matched > 0) {
    matched_mean_ = double(pass.matched) / double(q_.size());
    rms_mean_ = std::max(options_.min_rms_m, std::sqrt(pass.sum_r2 / double(pass.matched)));
  }
}

core::Pose ArticulatedTracker::predict(double t_s) const {
  if (!options_.predict || !have_previous_)
    return good_.pose;
  const double dt = good_.t_s - previous_good_.t_s;
  if (!(dt > 0))
    return good_.pose;
  const double f = std::clamp((t_s - good_.t_s) / dt, 0.0, 3.0);
  core::Pose p = good_.pose;
  p.root_position_m += f * (good_.pose.root_position_m - previous_good_.pose.root_position_m);
  for (std::size_t l = 0; l < p.local_rotations.size(); ++l) {
    const Eigen::Quaterniond delta =
        good_.pose.local_rotations[l] * previous_good_.pose.local_rotations[l].conjugate();
    const Eigen::AngleAxisd aa(delta.normalized());
    p.local_rotations[l] = (Eigen::Quaterniond(Eigen::AngleAxisd(f * aa.angle(), aa.axis())) *
                            good_.pose.local_rotations[l])
                               .normalized();
  }
  return p;
}

void ArticulatedTracker::make_q(const core::PointCloud& cloud) {
  subsampler_.run(cloud, options_.voxel_m);
  const std::vector<Eigen::Vector3f>& points = subsampler_.points();
  const std::vector<float>& counts = subsampler_.counts();
  q_.clear();
  q_index_.assign(points.size(), -1);
  float least = 0;
  if (!counts.empty() && options_.min_voxel_fraction > 0) {
    scratch_counts_ = counts;
    auto mid = scratch_counts_.begin() + std::ptrdiff_t(scratch_counts_.size() / 2);
    std::nth_element(scratch_counts_.begin(), mid, scratch_counts_.end());
    least = float(options_.min_voxel_fraction) * *mid;
  }
  for (std::size_t v = 0; v < points.size(); ++v)
    if (counts[v] >= least) {
      q_index_[v] = std::int32_t(q_.size());
      q_.push_back(points[v]);
    }
  q_order_ = morton_order(q_, options_.voxel_m);
  occupied_.build(q_, options_.voxel_m);
  if (options_.exclusive_support)
    support_.build(q_, options_.voxel_m);
  if (options_.free_space_fraction > 0)
    free_space_.build(q_);
}

void ArticulatedTracker::set_views(std::vector<core::Camera> views) {
  free_space_ = FreeSpace(std::move(views), options_.free_space);
}

TrackResult ArticulatedTracker::track(const core::PointCloud& cloud, double t_s) {
  if (!model_)
    throw core::Error("tracker: track() before initialise()");
  const double t_start = core::thread_cpu_ms();
  TrackResult result;
  FrameStats& stats = result.stats;
  stats.input_points = cloud.size();
  make_q(cloud);
  stats.subsample_ms = core::thread_cpu_ms() - t_start;
  const std::vector<Eigen::Vector3f>& q = q_;
  stats.fit_points = q.size();

  auto quality_ok = [&](const Pass& p) {
    const double fraction = q.empty() ? 0 : double(p.matched) / double(q.size());
    const double rms = p.matched ? std::sqrt(p.sum_r2 / double(p.matched)) : 0;
    return p.matched > 0 && fraction >= options_.min_matched_fraction &&
           fraction >= options_.relative_matched * matched_mean_ && rms <= options_.max_rms_m &&
           rms <= std::max(options_.min_rms_m, options_.relative_rms * rms_mean_);
  };

  core::Pose pose = state_ == TrackState::kLost ? good_.pose : predict(t_s);
  limit_torso(pose);
  Pass pass;
  bool good = false, searched = false;
  if (!q.empty()) {
    const double t0 = core::thread_cpu_ms();
    run_pass(pose, pass, true);
    stats.correspondence_ms += core::thread_cpu_ms() - t0;
    ++stats.passes;
    stats.errors.push_back(pass.error);
    fit(pose, pass, stats, options_.global_iterations, true);
    if (options_.limb_search)
      search_limbs(pose, pass, stats);
    good = quality_ok(pass);

    if (!good) {
      searched = true;
      // Search: the last good pose on the cloud's centre, turned about the vertical.
      const double t_rec = core::thread_cpu_ms();
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const Eigen::Vector3f& p : q)
        centre += p.cast<double>();
      centre /= double(q.size());
      for (int h = 0; h < options_.recovery_turns; ++h) {
        core::Pose start = good_.pose;
        start.root_position_m.x() = centre.x();
        start.root_position_m.z() = centre.z();
        const double angle = 2 * std::numbers::pi * h / options_.recovery_turns;
        start.local_rotations[0] =
            (Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())) *
             start.local_rotations[0])
                .normalized();
        Pass trial;
        std::vector<double> errors = fit_from(start, trial, stats);
        ++stats.hypotheses;
        if (trial.error < pass.error) {
          pose = start;
          std::swap(pass, trial);
          stats.errors = std::move(errors);
        }
      }
      // The best place, refined once more (a turned performer needs more steps than a frame).
      fit(pose, pass, stats, options_.global_iterations, true);
      if (options_.limb_search)
        search_limbs(pose, pass, stats);
      good = quality_ok(pass);
      stats.recovery_ms = core::thread_cpu_ms() - t_rec;
    }
  }

  stats.matched_points = pass.matched;
  stats.matched_fraction = q.empty() ? 0 : double(pass.matched) / double(q.size());
  stats.rms_m = pass.matched ? std::sqrt(pass.sum_r2 / double(pass.matched)) : 0;
  if (good) {
    // After a loss or a search the last two poses say nothing of the velocity.
    const bool recovered = state_ == TrackState::kLost || searched;
    if (!recovered) {
      previous_good_ = good_;
      have_previous_ = true;
    } else {
      have_previous_ = false;
    }
    good_ = {pose, t_s};
    state_ = recovered ? TrackState::kRecovered : TrackState::kTracking;
    matched_mean_ = 0.9 * matched_mean_ + 0.1 * stats.matched_fraction;
    rms_mean_ = 0.9 * rms_mean_ + 0.1 * stats.rms_m;
    if (options_.reliability_rate > 0)
      update_reliability(pass);
    q_labels_ = std::move(pass.labels);
    if (options_.refine_interval > 0 && !recovered) {
      accumulate(cloud, pose);
      if (++good_frames_ % options_.refine_interval == 0)
        refine_model(pose);
    }
  } else {
    state_ = TrackState::kLost;
    have_previous_ = false;
    q_labels_.assign(q.size(), -1);
  }
  result.state = state_;
  result.pose = good_.pose;
  result.link_transforms = core::forward_kinematics(skeleton_, result.pose);
  result.joint_positions_m = core::joint_positions(skeleton_, result.link_transforms);
  stats.total_ms = core::thread_cpu_ms() - t_start;
  return result;
}

double ArticulatedTracker::objective(const core::Pose& pose) {
  if (!model_)
    throw core::Error("tracker: objective() before initialise()");
  Pass pass;
  run_pass(pose, pass, false);
  return pass.error;
}

void ArticulatedTracker::last_labels(std::vector<std::int8_t>& labels) const {
  const std::vector<std::uint32_t>& voxel = subsampler_.voxel_of_point();
  labels.resize(voxel.size());
  for (std::size_t i = 0; i < voxel.size(); ++i)
    labels[i] = voxel[i] < q_index_.size() && q_index_[voxel[i]] >= 0
                    ? q_labels_[std::size_t(q_index_[voxel[i]])]
                    : std::int8_t(-1);
}

}  // namespace ti::skeleton
