// The performer at a moment: the motion's pose applied to the skinned body, plus the non-rigid
// motion rigid links cannot explain.
//
// Non-rigid effects (documented in docs/studio.md):
// - breathing: the chest and belly move along their normals by up to `breath_amplitude_m`, with a
//   period of `breath_period_s`;
// - the tunic lags: towards the hem its vertices follow the hips as they were `hem_lag_s` earlier,
//   and a travelling ripple runs round the hem.
//
// Thread-safety: immutable after construction; pose() is const and reentrant.
#pragma once

#include <memory>

#include "body.h"
#include "core/skeleton.h"
#include "motion.h"

namespace ti::studio {

struct PerformerOptions {
  double breath_amplitude_m = 0.007;
  double breath_period_s = 4.2;
  double hem_lag_s = 0.35;
  double hem_follow = 0.6;  // 0 = rigid tunic, 1 = the hem follows only the lagged hips
  double hem_ripple_m = 0.012;
};

struct PosedBody {
  double t_s = 0;
  core::Pose pose;
  std::vector<Eigen::Isometry3d> link_transforms;  // rest -> posed, per link
  std::vector<Eigen::Vector3d> joint_positions_m;  // per link
  std::vector<Eigen::Vector3f> positions;          // per vertex, world
  std::vector<Eigen::Vector3f> normals;            // per vertex, unit
};

class Performer {
 public:
  Performer(core::Skeleton skeleton, std::shared_ptr<const BodyMesh> body,
            std::shared_ptr<const Motion> motion, PerformerOptions options = {});

  const core::Skeleton& skeleton() const { return skeleton_; }
  const BodyMesh& body() const { return *body_; }
  const Motion& motion() const { return *motion_; }

  // Pose only (no mesh), cheap.
  core::Pose pose_at(double t_s) const { return motion_->pose_at(t_s); }
  PosedBody pose(double t_s) const;

 private:
  core::Skeleton skeleton_;
  std::shared_ptr<const BodyMesh> body_;
  std::shared_ptr<const Motion> motion_;
  PerformerOptions options_;
  int pelvis_ = 0;
};

}  // namespace ti::studio
