#include "performer.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace ti::studio {

Performer::Performer(core::Skeleton skeleton, std::shared_ptr<const BodyMesh> body,
                     std::shared_ptr<const Motion> motion, PerformerOptions options)
    : skeleton_(std::move(skeleton)),
      body_(std::move(body)),
      motion_(std::move(motion)),
      options_(options) {
  skeleton_.validate();
  if (!body_ || !motion_)
    throw core::Error("performer: no body or no motion");
  for (const auto& links : body_->weight_links)
    for (auto l : links)
      if (l >= skeleton_.links.size())
        throw core::Error("performer: the body is bound to link " + std::to_string(l) +
                          " but the skeleton has " + std::to_string(skeleton_.size()) + " links");
  pelvis_ = std::max(0, skeleton_.find("pelvis"));
}

PosedBody Performer::pose(double t_s) const {
  PosedBody out;
  out.t_s = t_s;
  out.pose = motion_->pose_at(t_s);
  out.link_transforms = core::forward_kinematics(skeleton_, out.pose);
  out.joint_positions_m = core::joint_positions(skeleton_, out.link_transforms);
  const core::Pose lagged_pose = motion_->pose_at(std::max(0.0, t_s - options_.hem_lag_s));
  const Eigen::Isometry3f lag =
      core::forward_kinematics(skeleton_, lagged_pose)[pelvis_].cast<float>();
  const Eigen::Isometry3f pelvis_now = out.link_transforms[pelvis_].cast<float>();

  std::vector<Eigen::Matrix3f> rot(skeleton_.links.size());
  std::vector<Eigen::Vector3f> trans(skeleton_.links.size());
  for (std::size_t l = 0; l < rot.size(); ++l) {
    rot[l] = out.link_transforms[l].linear().cast<float>();
    trans[l] = out.link_transforms[l].translation().cast<float>();
  }
  const BodyMesh& b = *body_;
  const std::size_t n = b.rest_positions.size();
  out.positions.resize(n);
  out.normals.resize(n);
  const float breath = float(options_.breath_amplitude_m *
                             std::sin(2 * std::numbers::pi * t_s / options_.breath_period_s));
  const float ripple_phase = float(2.6 * t_s);
  const Eigen::Vector3f pelvis_rest = skeleton_.links[pelvis_].joint_rest_m.cast<float>();
  for (std::size_t v = 0; v < n; ++v) {
    Eigen::Vector3f p = b.rest_positions[v];
    const Eigen::Vector3f& nr = b.rest_normals[v];
    if (b.breath[v] > 0)
      p += nr * (breath * b.breath[v]);
    Eigen::Vector3f q = Eigen::Vector3f::Zero(), nq = Eigen::Vector3f::Zero();
    for (int i = 0; i < BodyMesh::kMaxInfluences; ++i) {
      const float w = b.weights[v][i];
      if (w == 0)
        continue;
      const int l = b.weight_links[v][i];
      q += w * (rot[l] * p + trans[l]);
      nq += w * (rot[l] * nr);
    }
    const float hem = b.hem[v];
    if (hem > 0) {
      const float follow = float(options_.hem_follow) * hem;
      q = (1 - follow) * q + follow * (lag * p);
      // Ripple: radial displacement travelling round the hem.
      Eigen::Vector3f radial(p.x() - pelvis_rest.x(), 0, p.z() - pelvis_rest.z());
      const float r = radial.norm();
      if (r > 1e-6f) {
        const float theta = std::atan2(radial.x(), radial.z());
        radial = pelvis_now.linear() * (radial / r);
        q += radial * float(options_.hem_ripple_m * hem * std::sin(5 * theta + ripple_phase));
      }
    }
    out.positions[v] = q;
    const float len = nq.norm();
    out.normals[v] = len > 1e-12f ? Eigen::Vector3f(nq / len) : nr;
  }
  return out;
}

}  // namespace ti::studio
