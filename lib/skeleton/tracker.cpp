#include "tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/cpu_time.h"
#include "core/error.h"
#include "limb_search.h"
#include "morton.h"
#include "tracking_costs.h"

namespace ti::skeleton {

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

// The step of one level of the hierarchy from a pass's normal equations (S, g, at the posed
// joints): every link at `level` turns about its joint (the root also moves) as the sums over
// its subtree ask, the links below it carried along. sub_s and sub_g are scratch, per link.
// Returns false when no link at the level holds any match.
bool hierarchical_step(const core::Skeleton& skeleton, const std::vector<int>& depth, int level,
                       const std::vector<Matrix6d>& S, const std::vector<Vector6d>& g,
                       const std::vector<Eigen::Vector3d>& joints, std::vector<Matrix6d>& sub_s,
                       std::vector<Vector6d>& sub_g, Eigen::VectorXd& step) {
  const int links = skeleton.size();
  // Subtree sums: children follow their parents, so walk backwards.
  for (int l = 0; l < links; ++l) {
    sub_s[l] = S[l];
    sub_g[l] = g[l];
  }
  for (int l = links - 1; l > 0; --l) {
    sub_s[skeleton.links[l].parent] += sub_s[l];
    sub_g[skeleton.links[l].parent] += sub_g[l];
  }
  step.setZero();
  bool any = false;
  for (int l = 0; l < links; ++l) {
    if (depth[l] != level || sub_s[l].trace() <= 0)
      continue;
    any = true;
    const Eigen::Matrix<double, 3, 6> a = block_of_rotation(joints[l]);
    if (l == 0) {
      Eigen::Matrix<double, 6, 6> a6;
      a6.topRows<3>() = block_of_translation();
      a6.bottomRows<3>() = a;
      const Eigen::VectorXd x = solve_damped(a6 * sub_s[l] * a6.transpose(), a6 * sub_g[l], 1e-3);
      step.head<3>() = x.head<3>();
      step.segment<3>(3) = x.tail<3>();
    } else {
      step.segment<3>(3 + 3 * l) = solve_damped(a * sub_s[l] * a.transpose(), a * sub_g[l], 1e-3);
    }
  }
  return any;
}

// The global fit's normal equations (h, b over the root's translation and every link's
// rotation) from a pass's per-link sums (S, g, at the posed joints); chains: per link, its
// ancestors and itself.
void global_normal_equations(const std::vector<std::vector<int>>& chains,
                             const std::vector<Matrix6d>& S, const std::vector<Vector6d>& g,
                             const std::vector<Eigen::Vector3d>& joints, Eigen::MatrixXd& h,
                             Eigen::VectorXd& b) {
  const int links = int(chains.size());
  const Eigen::Matrix<double, 3, 6> at = block_of_translation();
  h.setZero();
  b.setZero();
  for (int l = 0; l < links; ++l) {
    if (S[l].trace() <= 0)
      continue;
    const std::vector<int>& chain = chains[l];
    // Parameter blocks that move link l: the translation and the rotations of its chain.
    std::vector<std::pair<int, Eigen::Matrix<double, 3, 6>>> blocks;
    blocks.emplace_back(0, at);
    for (int a : chain)
      blocks.emplace_back(3 + 3 * a, block_of_rotation(joints[a]));
    for (const auto& [ia, aa] : blocks) {
      const Eigen::Matrix<double, 3, 6> as = aa * S[l];
      b.segment<3>(ia) += aa * g[l];
      for (const auto& [ib, ab] : blocks)
        h.block<3, 3>(ia, ib) += as * ab.transpose();
    }
  }
}

}  // namespace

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
  limbs_ = find_limbs(skeleton_, subtree_, children);
  torso_ = torso_links(skeleton_, limbs_);
  directions_ = limb_directions(options_.limb_directions);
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
    Eigen::VectorXd step(dims);
    for (int level = 0; level <= max_depth_; ++level) {
      for (int it = 0; it < options_.hierarchical_iterations; ++it) {
        if (!hierarchical_step(skeleton_, depth_, level, pass.S, pass.g, pass.joints, sub_s, sub_g,
                               step) ||
            !try_step(step))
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
  for (int it = 0; it < global_iterations; ++it) {
    if (stale) {
      global_normal_equations(chain_, pass.S, pass.g, pass.joints, h, b);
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

// Long as one piece: the frame's sequence of the file comment (steps 1-6), in order in one place.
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
