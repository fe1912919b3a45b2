// Articulated ICP (ARTICP): fits an articulated skeleton to every frame's point cloud
// (docs/tracking.md).
//
// Given the skeleton's pose in the first frame, initialise() builds the tracking model (each
// link's surface in its rest frame, tracking_model.h). track() then, for every new frame:
// 1. predicts the pose from the two previous good ones (constant angular and linear velocity,
//    scaled to the time since the last frame; the last good pose after a lost frame or a search);
// 2. reduces the cloud to one point per `voxel_m` voxel ("cluster Q", voxel_subsample.h);
// 3. hierarchical ICP from the root out: the root gets a full rigid motion, every other link a
//    rotation about its joint with its parent (the articulation constraint), each fitted to the
//    points of its subtree with the links below it carried along, one level of the tree at a time;
// 4. a global fit: Levenberg-Marquardt over the root's translation and every link's rotation
//    together;
// 5. a limb search for limbs that lost their points (TrackerOptions::limb_search);
// 6. checks the fit: when too few points match or they match badly, the performer is searched
//    for (the last good pose placed on the cloud's centre and turned about the vertical in steps,
//    each start fitted); when even the best start fits badly, the frame is reported lost, the
//    pose stays where it was, and the next frame starts from there.
//
// Correspondences: every point of Q is matched, in the rest frame of every link whose bounding
// sphere holds it, to that link's nearest model point (closest_point_map.h: the fine maps
// within ModelOptions::reach_m first, the coarse ones within coarse_reach_m only for a point no
// fine map answers), and keeps the nearest. The error is point-to-plane (the model point's
// normal), with Huber weights beyond `huber_m`; unmatched points (clutter, parts the skeleton
// does not model) cost a constant, so they neither pull links nor reward a link for leaving.
// A match is charged its distance along the plane too, beyond a slack (TrackerOptions::slack_m),
// and counts by its model point's reliability: a weight learnt from the residuals matched to the
// point in past frames (TrackerOptions::reliability_rate), so that model parts that do not move
// with their link stop pulling it. The torso's links turn only so far from the first frame
// (TrackerOptions::torso_max_angle_deg).
//
// The objective E is the sum of the robust costs of all points of Q. Each step (of a level of the
// hierarchy, or of Levenberg-Marquardt) is kept only when E does not increase with the new
// correspondences, so E never increases within a frame: FrameStats::errors lists E after the
// prediction and after every kept step.
//
// Thread-safety: one tracker per stream; not reentrant (scratch buffers).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/point_cloud.h"
#include "core/skeleton.h"
#include "free_space.h"
#include "occupancy_grid.h"
#include "radii.h"
#include "support_grid.h"
#include "tracking_model.h"
#include "voxel_subsample.h"

namespace ti::skeleton {

struct TrackerOptions {
  ModelOptions model;
  // Measure the links' radii from the first frame before building the model (radii.h): for a
  // skeleton whose radii are guesses (a BVH hierarchy has none). skeleton() then has them.
  bool measure_radii = false;
  RadiusOptions radii;     // segmenting as model.segmentation does
  double voxel_m = 0.025;  // cluster Q voxel
  // Voxels of Q holding fewer than this fraction of the median voxel's input points are left out
  // (isolated depth noise; relative, so that the density of the input does not matter).
  double min_voxel_fraction = 0.2;
  double huber_m = 0.01;  // residual beyond which weights fall as 1/r
  // A match is charged its point-to-plane residual and, beyond slack_m, its distance along the
  // plane (a point past the edge of a model is not explained for nothing; 0: plane only).
  double slack_m = 0.015;
  int hierarchical_iterations = 1;  // steps per level of the tree
  int global_iterations = 6;        // Levenberg-Marquardt steps (kept or not)
  // The Levenberg-Marquardt fit also ends after this many rejected steps in a row (0: never; it
  // runs global_iterations steps). 2 makes a frame about 20 % faster, but the steps it leaves
  // out are the ones that hold the hardest frames (docs/benchmarks.md), so it is off.
  int global_max_rejections = 0;
  bool predict = true;  // constant-velocity prediction from the last two frames
  // Loss of track: the fraction of Q matched falls below min_matched_fraction, or below
  // relative_matched x its running mean over the good frames (the first frame's fraction to
  // start with: so clutter that never matches does not count), or the matched points' RMS
  // point-to-plane residual exceeds max_rms_m or relative_rms x its running mean (but never
  // counts as lost below min_rms_m, the depth noise of a good fit).
  double min_matched_fraction = 0.25;
  double relative_matched = 0.8;
  double max_rms_m = 0.03;
  double relative_rms = 2.0;
  double min_rms_m = 0.008;
  int recovery_turns = 8;  // hypotheses per recovery attempt, turned 360/n degrees apart
  // Limb search: when a link of a limb (a chain of links hanging from a branching link: legs,
  // arms, the head) and the links below it hold fewer than limb_support x the points they held
  // in the first frame, the link is tried in limb_directions directions about its joint (with
  // the next link as it was, or straightened), then the next link too from the best of those;
  // each place is scored by the objective over the points within the limb's reach. The best
  // limb_candidates are refined on their own (limb_refine_iterations Gauss-Newton steps over
  // the limb's rotations), the best three of them with the whole skeleton, and one is kept when
  // the whole objective falls.
  bool limb_search = true;
  double limb_support = 0.6;
  int limb_directions = 48;
  int limb_candidates = 8;
  int limb_refine_iterations = 4;
  // Model reliability: per model point, a running mean (rate reliability_rate per good frame; 0
  // turns it off) of the squared excess of the residuals matched to it over the
  // reliability_quantile of its link's residuals in that frame plus reliability_deadzone_m.
  // A point of weight 1 / (1 + mean / reliability_scale_m^2) explains a match by that fraction
  // and leaves the rest of it unexplained, so parts that do not move with their link (a tunic
  // over the thighs) stop pulling it. A link is judged only in frames where it holds at least
  // reliability_support x its first frame's points (a link off its points blames no point).
  double reliability_rate = 0.1;
  double reliability_quantile = 0.25;
  double reliability_deadzone_m = 0.01;
  double reliability_scale_m = 0.01;
  double reliability_support = 0.7;
  // The torso's links (below the root, in no limb: spine, chest) turn at most this far from
  // their first frame's rotation relative to their parent (a pelvis turned round with a spine
  // twisted back is no pose; 0: no limit).
  double torso_max_angle_deg = 40;
  // Every sampled model point (one per ModelOptions::coarse_voxel_m) with no point of Q in its
  // voxel of Q's grid or the 26 around it costs this fraction of an unexplained point, times its
  // reliability: a limb placed where nothing was seen pays for it (0: free).
  double uncovered_fraction = 0.1;
  // ... and only points of Q matched to the model point's own link count as near it
  // (support_grid.h): a link lying on points another link explains pays as one lying on nothing.
  bool exclusive_support = false;
  // Free space (free_space.h), once set_views() gave the cameras: every sampled model point where
  // a view saw through costs this fraction of an unexplained point instead, times its reliability:
  // a limb placed in front of what a camera saw, or outside the performer's silhouette in a view,
  // pays for it (0: off).
  double free_space_fraction = 0;
  FreeSpaceOptions free_space;
  // A model refined over time: the points matched to each link in good frames (the cloud's points
  // whose voxel of Q was matched) are kept in the link's rest frame (one mean per refine_voxel_m
  // voxel, its count halved whenever it passes refine_max_count so that old frames fade), and
  // every refine_interval good frames each model point moves along its normal to the mean of
  // those within refine_radius_m (refine_link_surface): the noise of many frames averages out
  // and the first frame's thick shell of stereo depth thins. 0: the first frame's model stays.
  int refine_interval = 0;
  double refine_voxel_m = 0.01;
  double refine_radius_m = 0.025;
  double refine_max_count = 30;
};

enum class TrackState : std::uint8_t {
  kTracking,   // the fit is good
  kLost,       // this frame's fit was bad: the pose is the last good one
  kRecovered,  // good again after lost frames, or found by a search after a jump
};
const char* state_name(TrackState state);  // "tracking", "lost", "recovered"

struct FrameStats {
  std::size_t input_points = 0;
  std::size_t fit_points = 0;      // |Q|
  std::size_t matched_points = 0;  // points of Q with a correspondence at the end
  double matched_fraction = 0;
  double rms_m = 0;            // RMS point-to-plane residual of the matched points
  std::vector<double> errors;  // E after the prediction and after every kept step
  int passes = 0;              // correspondence passes (one per step tried)
  int rejected_steps = 0;
  int hypotheses = 0;      // poses tried by a recovery search (0 when none)
  int limbs_searched = 0;  // limbs that had lost their points and were searched for
  int limbs_found = 0;     // of which a better place was found
  // CPU time of the calling thread, milliseconds. correspondence_ms is the part of the others
  // spent matching points (it is included in hierarchical_ms, global_ms and recovery_ms).
  double subsample_ms = 0, correspondence_ms = 0, hierarchical_ms = 0, global_ms = 0,
         limb_search_ms = 0, recovery_ms = 0, total_ms = 0;
};

struct TrackResult {
  TrackState state = TrackState::kTracking;
  core::Pose pose;
  std::vector<Eigen::Isometry3d> link_transforms;  // rest -> posed
  std::vector<Eigen::Vector3d> joint_positions_m;
  FrameStats stats;
};

class ArticulatedTracker {
 public:
  // Throws core::Error for an invalid skeleton (or one of more than 127 links) or options.
  explicit ArticulatedTracker(core::Skeleton skeleton, TrackerOptions options = {});

  const core::Skeleton& skeleton() const { return skeleton_; }
  const TrackerOptions& options() const { return options_; }
  bool initialised() const { return model_.has_value(); }
  const TrackingModel& model() const { return *model_; }

  // Builds the model from the first frame, where the skeleton has `pose` (measuring the radii
  // first when TrackerOptions::measure_radii), and makes it the last good pose at time t_s.
  // Throws core::Error when the cloud gives no link a model.
  void initialise(const core::PointCloud& cloud, const core::Pose& pose, double t_s = 0);

  // The cameras that saw the clouds (each cluster's reference camera, world frame), for the
  // free-space term (TrackerOptions::free_space_fraction); none (the default): no such term.
  // Throws core::Error for a camera without an image size.
  void set_views(std::vector<core::Camera> views);

  // Fits the skeleton to `cloud` taken at t_s (seconds, increasing; used for the prediction).
  // Needs initialise() first (throws core::Error otherwise).
  TrackResult track(const core::PointCloud& cloud, double t_s);

  // Per point of the cloud last passed to track(), the link its voxel of Q was matched to within
  // the fine reach (-1: none, and every point of a lost frame).
  void last_labels(std::vector<std::int8_t>& labels) const;

  // The objective E of `pose` against the cloud last passed to track(), with the reliability
  // weights as they are now (see the file comment).
  double objective(const core::Pose& pose);

  // Per model point of `link` (model().links[link].points), its reliability weight: 1 for a
  // point that moves with its link, towards 0 for one that does not (TrackerOptions). Throws
  // std::out_of_range before initialise() or for a link the skeleton does not have.
  const std::vector<float>& reliability(int link) const { return weights_.at(std::size_t(link)); }

  // The last good pose.
  const core::Pose& pose() const { return good_.pose; }
  TrackState state() const { return state_; }

 private:
  struct Pass;
  struct Keyframe {
    core::Pose pose;
    double t_s = 0;
  };

  // Matches Q at `pose` and prices it (E); with `accumulate`, also sums the normal equations.
  void run_pass(const core::Pose& pose, Pass& out, bool accumulate);
  void sum_pass(Pass& pass) const;  // the normal equations of a pass's matches
  core::Pose predict(double t_s) const;
  void make_q(const core::PointCloud& cloud);  // cluster Q of a cloud into q_
  void search_limbs(core::Pose& pose, Pass& pass, FrameStats& stats);
  void update_reliability(const Pass& pass);
  // The points of a good frame, per link (their voxel of Q's), in its rest frame.
  void accumulate(const core::PointCloud& cloud, const core::Pose& pose);
  void refine_model(const core::Pose& pose);
  // A fresh pass at `pose` and a fit from there; adds the passes, rejected steps and matching
  // time to `stats` and returns the fit's sequence of E.
  std::vector<double> fit_from(core::Pose& pose, Pass& pass, FrameStats& stats);
  void fit(core::Pose& pose, Pass& pass, FrameStats& stats, int global_iterations,
           bool hierarchical);
  core::Pose apply_step(const core::Pose& pose, const Eigen::VectorXd& step) const;
  void limit_torso(core::Pose& pose) const;

  core::Skeleton skeleton_;
  TrackerOptions options_;
  std::optional<TrackingModel> model_;
  std::vector<int> depth_;                   // per link
  std::vector<int> limbs_;                   // first links of limbs (see limb_search)
  std::vector<int> torso_;                   // links in no limb, but the root
  core::Pose reference_;                     // the first frame's pose
  std::vector<std::vector<int>> subtree_;    // per link: itself and its descendants
  std::vector<Eigen::Vector3d> directions_;  // of the limb search, unit
  std::vector<double> expected_;             // per link: points of Q in the first frame
  double matched_mean_ = 1;                  // running mean of the good frames' matched fraction
  double rms_mean_ = 0;                      // ... and of their RMS residual
  std::vector<std::vector<int>> chain_;      // per link: its ancestors and itself, root first
  int max_depth_ = 0;
  Keyframe good_, previous_good_;
  bool have_previous_ = false;
  TrackState state_ = TrackState::kTracking;
  VoxelSubsampler subsampler_;
  OccupancyGrid occupied_;              // where Q has points
  FreeSpace free_space_;                // where the views saw through, from Q
  SupportGrid support_;                 // which links Q's points were matched to, per pass
  std::vector<Eigen::Vector3f> q_;      // cluster Q of the last cloud
  std::vector<std::uint32_t> q_order_;  // Q's indices in the Morton order of its voxels
  std::vector<std::int32_t> q_index_;   // per voxel of the subsampler: its point in q_, or -1
  std::vector<float> scratch_counts_;
  std::vector<std::int8_t> q_labels_;        // per point of Q, after the last pass with labels
  std::vector<std::vector<float>> weights_;  // per link, per model point: reliability weight
  std::vector<std::vector<float>> excess_;   // ... and its running mean excess squared residual
  struct Observed {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();  // rest frame
    float count = 0;
  };
  std::vector<std::unordered_map<std::uint64_t, Observed>> observed_;  // per link, per voxel
  int good_frames_ = 0;                                                // since initialise()
};

}  // namespace ti::skeleton
