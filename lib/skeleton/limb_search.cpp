// The limb search (tracker.h, TrackerOptions::limb_search): ArticulatedTracker::search_limbs and
// its pieces.
#include "limb_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/cpu_time.h"
#include "tracker.h"
#include "tracking_costs.h"

namespace ti::skeleton {

std::vector<int> find_limbs(const core::Skeleton& skeleton,
                            const std::vector<std::vector<int>>& subtree,
                            const std::vector<int>& children) {
  std::vector<int> limbs;
  const int n = skeleton.size();
  // A limb: a link below a branching link whose subtree is a chain.
  for (int l = 1; l < n; ++l) {
    const int p = skeleton.links[l].parent;
    bool chain = true;
    for (int d : subtree[l])
      chain = chain && children[d] <= 1;
    if (children[p] >= 2 && chain)
      for (int d : subtree[l])
        limbs.push_back(d);  // the chain's links, top first
  }
  return limbs;
}

std::vector<int> torso_links(const core::Skeleton& skeleton, const std::vector<int>& limbs) {
  std::vector<int> torso;
  const int n = skeleton.size();
  // The torso: links below the root that are in no limb (spine, chest).
  for (int l = 1; l < n; ++l) {
    if (std::find(limbs.begin(), limbs.end(), l) == limbs.end())
      torso.push_back(l);
  }
  return torso;
}

std::vector<Eigen::Vector3d> limb_directions(int nd) {
  std::vector<Eigen::Vector3d> directions;
  // Directions a limb is tried in: a Fibonacci lattice on the sphere.
  for (int k = 0; k < nd; ++k) {
    const double z = 1 - (2 * k + 1) / double(nd);
    const double phi = k * std::numbers::pi * (3 - std::sqrt(5.0));
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    directions.emplace_back(r * std::cos(phi), z, r * std::sin(phi));
  }
  return directions;
}

namespace {

using Scored = std::vector<std::pair<double, core::Pose>>;  // the few lowest, ascending

// The points within the limb's reach, and what each costs explained by the other links:
// the objective over them is what a place of the limb changes.
struct LimbPoints {
  std::vector<std::uint32_t> local;
  std::vector<double> other_cost;
  std::size_t unexplained = 0;  // of them: matched to no link or to one of the limb's
};

LimbPoints limb_points(const std::vector<Eigen::Vector3f>& q, const Eigen::Vector3f& joint,
                       float near2, const std::vector<PosedLink>& others, float reach2,
                       const Costs& costs, const std::vector<std::int8_t>& labels,
                       const std::vector<bool>& in) {
  LimbPoints lp;
  std::vector<std::uint32_t>& local = lp.local;
  std::vector<double>& other_cost = lp.other_cost;
  std::size_t& unexplained = lp.unexplained;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if ((q[i] - joint).squaredNorm() > near2)
      continue;
    const Match m = match_point(q[i], others, reach2);
    local.push_back(std::uint32_t(i));
    other_cost.push_back(costs.of(m, others));
    unexplained += labels[i] < 0 || in[labels[i]];
  }
  return lp;
}

// The objective over a limb's points at pose p, with the links in `which` placed there and each
// point charged no more than the other links charge it.
struct LimbObjective {
  const core::Skeleton& skeleton;
  const TrackingModel& model;
  const std::vector<std::vector<float>>& weights;
  const std::vector<Eigen::Vector3f>& q;
  const LimbPoints& points;
  const Costs& costs;
  float reach2, fine2;
  bool exclusive;
  SupportGrid& support;
  const OccupancyGrid& occupied;
  FreeSpace& free_space;

  double operator()(const core::Pose& p, const std::vector<bool>& which) const {
    const std::vector<std::uint32_t>& local = points.local;
    const std::vector<double>& other_cost = points.other_cost;
    const std::vector<PosedLink> mine =
        pose_links(model, weights, core::forward_kinematics(skeleton, p), &which);
    double e = 0;
    for (std::size_t j = 0; j < local.size(); ++j) {
      const Match m = match_point(q[local[j]], mine, reach2);
      const double c = costs.of(m, mine);
      e += std::min(other_cost[j], c);
      if (exclusive && c < other_cost[j] && m.a >= 0 && m.d2 <= fine2)
        support.mark(local[j], mine[m.a].link);
    }
    e += uncovered_cost(mine, occupied, exclusive ? &support : nullptr, free_space, costs);
    if (exclusive)
      for (const std::uint32_t i : local)
        support.clear(i);
    return e;
  }
};

// Keeps (e, p) among the `capacity` lowest of `list` when e is below `limit`.
void keep(Scored& list, std::size_t capacity, double e, double limit, const core::Pose& p) {
  if (e >= limit || (list.size() == capacity && e >= list.back().first))
    return;
  if (list.size() == capacity)
    list.pop_back();
  list.insert(std::upper_bound(list.begin(), list.end(), e,
                               [](double v, const auto& b) { return v < b.first; }),
              {e, p});
}

// The link swung to `d`, keeping its twist, in a pose whose global rotations are `g`.
core::Pose swung(const core::Skeleton& skeleton, const core::Pose& from,
                 const std::vector<Eigen::Quaterniond>& g, int link, const Eigen::Vector3d& d) {
  core::Pose p = from;
  const Eigen::Vector3d a = g[link] * skeleton.links[link].axis_rest();
  const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(a, d);
  const int up = skeleton.links[link].parent;
  p.local_rotations[link] = (g[up].conjugate() * swing * g[link]).normalized();
  return p;
}

// The best places of a limb whose first link is `limb` (and `child` the next, or -1) below
// `current`, the objective at `pose`.
Scored place_limb(const LimbObjective& local_error, const std::vector<Eigen::Vector3d>& directions,
                  const core::Pose& pose, int limb, int child, const std::vector<bool>& in,
                  double current, std::size_t capacity) {
  const core::Skeleton& skeleton = local_error.skeleton;
  std::vector<bool> top_only(in.size(), false);
  top_only[limb] = true;
  const std::vector<Eigen::Quaterniond> global = core::global_rotations(skeleton, pose);
  Scored best, best_top;
  // Stage 1: the limb's first link in every direction, the rest of the limb as it is or
  // straightened, scored over the whole limb; and scored by the first link alone (so that a
  // wrongly bent knee or elbow does not hide the right direction).
  for (const Eigen::Vector3d& d : directions) {
    core::Pose p = swung(skeleton, pose, global, limb, d);
    keep(best, capacity, local_error(p, in), current, p);
    if (child < 0)
      continue;
    keep(best_top, capacity, local_error(p, top_only), std::numeric_limits<double>::infinity(), p);
    p.local_rotations[child] = Eigen::Quaterniond::Identity();
    keep(best, capacity, local_error(p, in), current, p);
  }
  if (child >= 0) {
    // Stage 2: from each of the best places, the next link in every direction too.
    Scored seeds = best;
    seeds.insert(seeds.end(), best_top.begin(), best_top.end());
    for (const auto& [e, p1] : seeds) {
      const std::vector<Eigen::Quaterniond> g1 = core::global_rotations(skeleton, p1);
      for (const Eigen::Vector3d& d : directions) {
        const core::Pose p = swung(skeleton, p1, g1, child, d);
        keep(best, capacity, local_error(p, in), current, p);
      }
    }
  }
  return best;
}

// A place refined on its own: Gauss-Newton over the limb's rotations (`links`, `slot` their
// place among them per link), from the points within its reach that it explains better than
// the other links do; `apply_step` is the tracker's.
template <class ApplyStep>
void refine_limb(const LimbObjective& local_error, const std::vector<int>& links,
                 const std::vector<bool>& in, const std::vector<int>& slot,
                 const std::vector<std::vector<int>>& chain, int iterations,
                 const ApplyStep& apply_step, core::Pose& p, double& e) {
  const core::Skeleton& skeleton = local_error.skeleton;
  const std::vector<std::uint32_t>& local = local_error.points.local;
  const std::vector<double>& other_cost = local_error.points.other_cost;
  const std::vector<Eigen::Vector3f>& q = local_error.q;
  const Costs& costs = local_error.costs;
  const float reach2 = local_error.reach2;
  for (int it = 0; it < iterations; ++it) {
    const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(skeleton, p);
    const std::vector<Eigen::Vector3d> joints = core::joint_positions(skeleton, t);
    const std::vector<PosedLink> mine = pose_links(local_error.model, local_error.weights, t, &in);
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
      for (int a : chain[links[k]])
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
    Eigen::VectorXd step = Eigen::VectorXd::Zero(3 + 3 * skeleton.size());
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
}

}  // namespace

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
    const std::vector<Eigen::Isometry3d> t_now = core::forward_kinematics(skeleton_, pose);
    std::vector<bool> out(in.size());
    for (std::size_t l = 0; l < in.size(); ++l)
      out[l] = !in[l];
    const std::vector<PosedLink> others = pose_links(*model_, weights_, t_now, &out);
    const LimbPoints points = limb_points(q, joint, near2, others, reach2, costs, pass.labels, in);
    if (double(points.unexplained) < 0.3 * expected)
      continue;  // the limb is hidden or gone: nothing to find
    ++stats.limbs_searched;
    searched[limb] = true;
    const LimbObjective local_error{skeleton_, *model_,   weights_,
                                    q,         points,    costs,
                                    reach2,    fine2,     options_.exclusive_support,
                                    support_,  occupied_, free_space_};

    const int child = links.size() > 1 ? links[1] : -1;
    const double current = local_error(pose, in);
    const auto capacity = std::size_t(std::max(3, options_.limb_candidates));
    Scored best = place_limb(local_error, directions_, pose, limb, child, in, current, capacity);
    // Each place refined on its own: Gauss-Newton over the limb's rotations, from the points
    // within its reach that it explains better than the other links do.
    std::vector<int> slot(in.size(), -1);  // per link: its place among the limb's
    for (std::size_t k = 0; k < links.size(); ++k)
      slot[links[k]] = int(k);
    const auto step = [this](const core::Pose& p, const Eigen::VectorXd& s) {
      return apply_step(p, s);
    };
    if (options_.limb_refine_iterations > 0) {
      for (auto& [e, p] : best)
        refine_limb(local_error, links, in, slot, chain_, options_.limb_refine_iterations, step, p,
                    e);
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

}  // namespace ti::skeleton
