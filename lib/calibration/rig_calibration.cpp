#include "rig_calibration.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <optional>

#include "bundle_adjustment.h"
#include "core/error.h"
#include "io/rig_file.h"
#include "projection.h"

namespace ti::calibration {

namespace {

// X_to = r X_from + t.
struct Pose {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};
Pose inverse(const Pose& p) {
  return {p.r.transpose(), -(p.r.transpose() * p.t)};
}
Pose operator*(const Pose& a, const Pose& b) {
  return {a.r * b.r, a.r * b.t + a.t};
}

struct SingleCamera {
  LensParameters lens;
  std::map<int, Pose> board_to_camera;  // per frame
  double rms_px = 0;
};

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

SingleCamera calibrate_single(const CameraViews& cam, const std::vector<Eigen::Vector3d>& object,
                              const CalibrationOptions& o) {
  std::vector<cv::Point3f> obj;
  for (const Eigen::Vector3d& p : object)
    obj.emplace_back(float(p.x()), float(p.y()), float(p.z()));
  const auto to_cv = [](const std::vector<Eigen::Vector2d>& px) {
    std::vector<cv::Point2f> out;
    for (const Eigen::Vector2d& p : px)
      out.emplace_back(float(p.x()), float(p.y()));
    return out;
  };
  // Views spread evenly over the capture (neighbouring frames see nearly the same thing).
  std::vector<const std::vector<Eigen::Vector2d>*> all;
  for (const auto& [frame, px] : cam.views)
    all.push_back(&px);
  const int n = std::min<int>(int(all.size()), o.initial_views);
  std::vector<std::vector<cv::Point3f>> objects(std::size_t(n), obj);
  std::vector<std::vector<cv::Point2f>> images;
  for (int i = 0; i < n; ++i)
    images.push_back(to_cv(*all[std::size_t(i) * all.size() / std::size_t(n)]));
  cv::Mat k, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  SingleCamera out;
  out.rms_px = cv::calibrateCamera(
      objects, images, cv::Size(cam.width, cam.height), k, dist, rvecs, tvecs, cv::CALIB_FIX_K3,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  out.lens << k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2),
      dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3);
  for (const auto& [frame, px] : cam.views) {
    cv::Mat rvec, tvec, r;
    cv::solvePnP(obj, to_cv(px), k, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
    cv::Rodrigues(rvec, r);
    Pose p;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b)
        p.r(a, b) = r.at<double>(a, b);
      p.t[a] = tvec.at<double>(a);
    }
    out.board_to_camera[frame] = p;
  }
  return out;
}

// Root-mean-square reprojection error of `views` (frame -> corners) of a camera with `lens` at
// `world_to_camera`, over the frames whose board pose is known.
double rms_over_known(const LensParameters& lens, const Pose& world_to_camera,
                      const std::map<int, std::vector<Eigen::Vector2d>>& views,
                      const std::map<int, int>& board_of_frame,
                      const std::vector<std::optional<Pose>>& boards,
                      const std::vector<Eigen::Vector3d>& object) {
  double sum = 0;
  long count = 0;
  for (const auto& [frame, px] : views) {
    const std::optional<Pose>& b = boards[board_of_frame.at(frame)];
    if (!b)
      continue;
    const Pose board_to_camera = world_to_camera * *b;
    for (std::size_t k = 0; k < object.size(); ++k) {
      const Eigen::Vector3d xc = board_to_camera.r * object[k] + board_to_camera.t;
      const double e2 = xc.z() < 1e-3 ? 1e6 : (project_point(lens, xc) - px[k]).squaredNorm();
      sum += std::min(e2, 1e6);
      ++count;
    }
  }
  return count ? std::sqrt(sum / count) : 1e9;
}

}  // namespace

std::string camera_name(int cluster, core::CameraRole role) {
  return "cluster " + std::to_string(cluster) + " " + std::string(core::role_name(role));
}

// Long as one piece: steps 1-3, the floor and the world frame hand on their intermediate results.
RigCalibration calibrate_rig(const std::vector<CameraViews>& cams, const CalibrationOptions& o,
                             const std::function<void(const std::string&)>& progress) {
  o.board.validate();
  const auto say = [&](const std::string& line) {
    if (progress)
      progress(line);
  };
  const std::vector<Eigen::Vector3d> object = o.board.corners();
  if (cams.empty())
    throw core::Error("calibration: no cameras");
  for (const CameraViews& c : cams) {
    if (int(c.views.size()) < o.min_views)
      throw core::Error(
          format("%s saw the whole board in %d frames; at least %d are needed: "
                 "carry the board in front of it more (docs/calibration.md)",
                 camera_name(c.cluster, c.role).c_str(), int(c.views.size()), o.min_views));
    for (const auto& [frame, px] : c.views)
      if (px.size() != object.size())
        throw core::Error(format("%s, frame %d: %d corners, the board has %d",
                                 camera_name(c.cluster, c.role).c_str(), frame, int(px.size()),
                                 int(object.size())));
  }

  // 1. Each camera alone.
  std::vector<SingleCamera> single;
  for (const CameraViews& c : cams) {
    single.push_back(calibrate_single(c, object, o));
    say(format("%-20s %4d views, alone: fx %.2f fy %.2f cx %.2f cy %.2f, rms %.3f px",
               camera_name(c.cluster, c.role).c_str(), int(c.views.size()), single.back().lens[0],
               single.back().lens[1], single.back().lens[2], single.back().lens[3],
               single.back().rms_px));
  }

  // 2. Poses in the world: a walk of the camera-board graph from the board on the floor.
  // One board pose per frame; the first frame of the board on the floor is the adjustment's
  // reference (fixed), the world frame comes after the adjustment from the floor.
  std::set<int> frames;
  for (const CameraViews& c : cams)
    for (const auto& [frame, px] : c.views)
      frames.insert(frame);
  int reference_frame = -1;
  for (int f : frames)
    if (o.floor_frames.count(f)) {
      reference_frame = f;
      break;
    }
  if (reference_frame < 0)
    throw core::Error(
        format("no camera saw the board standing on the floor (frames %d to %d): "
               "it shows where the floor is (docs/calibration.md)",
               o.floor_frames.empty() ? 0 : *o.floor_frames.begin(),
               o.floor_frames.empty() ? -1 : *o.floor_frames.rbegin()));
  std::map<int, int> board_of_frame;
  std::vector<int> frame_of_board = {reference_frame};
  board_of_frame[reference_frame] = 0;
  for (int f : frames)
    if (f != reference_frame) {
      board_of_frame[f] = int(frame_of_board.size());
      frame_of_board.push_back(f);
    }
  std::vector<std::optional<Pose>> boards(frame_of_board.size());
  boards[0] = Pose{};
  std::vector<std::optional<Pose>> cameras(cams.size());
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t c = 0; c < cams.size(); ++c) {
      if (cameras[c])
        continue;
      std::optional<Pose> best;
      double best_rms = 1e18;
      for (const auto& [frame, b2c] : single[c].board_to_camera) {
        const std::optional<Pose>& b = boards[board_of_frame.at(frame)];
        if (!b)
          continue;
        const Pose candidate = b2c * inverse(*b);
        const double rms = rms_over_known(single[c].lens, candidate, cams[c].views, board_of_frame,
                                          boards, object);
        if (rms < best_rms) {
          best_rms = rms;
          best = candidate;
        }
      }
      if (best) {
        cameras[c] = best;
        changed = true;
      }
    }
    for (std::size_t c = 0; c < cams.size(); ++c) {
      if (!cameras[c])
        continue;
      for (const auto& [frame, b2c] : single[c].board_to_camera) {
        std::optional<Pose>& b = boards[board_of_frame.at(frame)];
        if (!b) {
          b = inverse(*cameras[c]) * b2c;
          changed = true;
        }
      }
    }
  }
  for (std::size_t c = 0; c < cams.size(); ++c)
    if (!cameras[c])
      throw core::Error(camera_name(cams[c].cluster, cams[c].role) +
                        " shares no board pose with the cameras linked to the others: carry the "
                        "board where it and a neighbouring cluster see it together");

  // 3. Everything together.
  BundleProblem problem;
  problem.points = object;
  for (std::size_t c = 0; c < cams.size(); ++c)
    problem.cameras.push_back({cameras[c]->r, cameras[c]->t, single[c].lens});
  for (std::size_t b = 0; b < boards.size(); ++b)
    problem.boards.push_back({boards[b]->r, boards[b]->t, b == 0});
  for (std::size_t c = 0; c < cams.size(); ++c)
    for (const auto& [frame, px] : cams[c].views)
      problem.views.push_back({int(c), board_of_frame.at(frame), px});
  say(format("bundle adjustment: %d cameras, %d board poses, %d views, %d corners",
             int(cams.size()), int(boards.size()), int(problem.views.size()),
             int(problem.views.size() * object.size())));
  BundleOptions bo;
  bo.max_iterations = o.max_iterations;
  BundleReport br = bundle_adjust(problem, bo);
  say(format("bundle adjustment: rms %.3f px -> %.3f px in %d iterations", br.initial_rms_px,
             br.final_rms_px, br.iterations));
  // Views that the adjusted rig does not explain (a corner found on the wrong square, a board
  // seen in a reflection) are dropped, and the adjustment runs again without them.
  std::vector<int> rejected(cams.size(), 0);
  {
    std::vector<double> view_rms;
    for (const BoardView& v : problem.views) {
      double sum = 0;
      for (double e : reprojection_errors(problem, v))
        sum += e * e;
      view_rms.push_back(std::sqrt(sum / double(v.pixels.size())));
    }
    std::vector<double> sorted = view_rms;
    std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
    const double limit = std::max(o.outlier_px, 6 * sorted[sorted.size() / 2]);
    std::vector<BoardView> kept;
    for (std::size_t i = 0; i < problem.views.size(); ++i) {
      if (view_rms[i] > limit)
        ++rejected[std::size_t(problem.views[i].camera)];
      else
        kept.push_back(std::move(problem.views[i]));
    }
    if (kept.size() < problem.views.size()) {
      say(format("bundle adjustment: %d views with rms above %.2f px dropped",
                 int(problem.views.size() - kept.size()), limit));
      problem.views = std::move(kept);
      const double before = br.initial_rms_px;
      br = bundle_adjust(problem, bo);
      br.initial_rms_px = before;
      say(format("bundle adjustment: rms %.3f px in %d more iterations", br.final_rms_px,
                 br.iterations));
    }
  }

  RigCalibration out;
  out.board_poses = int(boards.size());
  out.iterations = br.iterations;
  out.initial_rms_px = br.initial_rms_px;
  out.rms_px = br.final_rms_px;

  // The floor: the bottom edge of the board standing on it, in every floor frame still seen.
  std::vector<bool> board_seen(problem.boards.size(), false);
  for (const BoardView& v : problem.views)
    board_seen[std::size_t(v.board)] = true;
  std::vector<Eigen::Vector3d> floor_points;
  const double edge_x = o.board.pattern_width_m() / 2 + o.board.margin_m;
  const double edge_y = o.board.pattern_height_m() / 2 + o.board.margin_m;
  for (int f : o.floor_frames) {
    const auto it = board_of_frame.find(f);
    if (it == board_of_frame.end() || !board_seen[std::size_t(it->second)])
      continue;
    const AdjustedBoard& b = problem.boards[std::size_t(it->second)];
    for (double sx : {-1.0, 1.0})
      floor_points.push_back(b.board_to_world * Eigen::Vector3d(sx * edge_x, edge_y, 0) + b.t);
  }
  if (floor_points.size() < 4)
    throw core::Error(
        "the views of the board standing on the floor were all left out as not "
        "explained by the rest: capture the floor frames again (docs/calibration.md)");
  Eigen::Vector3d floor_centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& q : floor_points)
    floor_centre += q;
  floor_centre /= double(floor_points.size());
  Eigen::Matrix3Xd spread(3, long(floor_points.size()));
  for (std::size_t i = 0; i < floor_points.size(); ++i)
    spread.col(long(i)) = floor_points[i] - floor_centre;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(spread, Eigen::ComputeFullU);
  const double width_m = svd.singularValues()[1] / std::sqrt(double(floor_points.size()));
  if (width_m < 0.1)
    throw core::Error(
        format("the board stood on the floor at only one place, or along one line "
               "(%.2f m across): stand it at three places or more around the room "
               "(docs/calibration.md)",
               2 * width_m));
  Eigen::Vector3d up = svd.matrixU().col(2);
  Eigen::Vector3d camera_mean = Eigen::Vector3d::Zero();
  for (const AdjustedCamera& c : problem.cameras)
    camera_mean += -(c.world_to_camera.transpose() * c.t);
  camera_mean /= double(problem.cameras.size());
  if (up.dot(camera_mean - floor_centre) < 0)
    up = -up;
  double floor_sq = 0;
  for (const Eigen::Vector3d& q : floor_points)
    floor_sq += std::pow(up.dot(q - floor_centre), 2);
  out.floor_points = int(floor_points.size());
  out.floor_rms_mm = 1000 * std::sqrt(floor_sq / double(floor_points.size()));
  say(format("floor: %d points of the board's bottom edge, %.2f mm from their plane (rms)",
             out.floor_points, out.floor_rms_mm));

  // The world frame: y up from the floor, which is y = 0; the origin on the floor below the mean
  // of the reference cameras' centres, and +z towards the first cluster's reference camera (the
  // middle of the rig, facing its first cluster).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  int references = 0;
  std::size_t first_reference = cams.size();
  for (std::size_t c = 0; c < cams.size(); ++c) {
    if (cams[c].role != core::CameraRole::kReference)
      continue;
    origin += -(problem.cameras[c].world_to_camera.transpose() * problem.cameras[c].t);
    ++references;
    if (first_reference == cams.size() || cams[c].cluster < cams[first_reference].cluster)
      first_reference = c;
  }
  if (references == 0)
    throw core::Error("calibration: no reference cameras");
  origin /= references;
  origin -= up.dot(origin - floor_centre) * up;
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(up, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Vector3d ahead = level * (-(problem.cameras[first_reference].world_to_camera.transpose() *
                                     problem.cameras[first_reference].t) -
                                   origin);
  ahead.y() = 0;
  const double heading = ahead.norm() > 1e-9 ? std::atan2(ahead.x(), ahead.z()) : 0.0;
  Pose to_world;  // adjustment frame -> world
  to_world.r = Eigen::AngleAxisd(-heading, Eigen::Vector3d::UnitY()).toRotationMatrix() * level;
  to_world.t = -(to_world.r * origin);
  std::map<int, core::Cluster> clusters;
  std::map<int, std::array<bool, core::kCamerasPerCluster>> have;
  std::vector<CameraReport> reports(cams.size());
  for (std::size_t c = 0; c < cams.size(); ++c) {
    CameraReport& r = reports[c];
    r.cluster = cams[c].cluster;
    r.role = cams[c].role;
    r.views = int(cams[c].views.size());
    r.rejected = rejected[c];
    r.initial_rms_px = single[c].rms_px;
    double sum = 0;
    long n = 0;
    for (const BoardView& v : problem.views) {
      if (v.camera != int(c))
        continue;
      if (v.board == 0)
        ++r.floor_views;
      for (double e : reprojection_errors(problem, v)) {
        sum += e * e;
        ++n;
        r.max_px = std::max(r.max_px, e);
      }
    }
    r.rms_px = n ? std::sqrt(sum / n) : 0;
    core::Cluster& cl = clusters[cams[c].cluster];
    cl.id = cams[c].cluster;
    auto& seen = have[cams[c].cluster];
    const int ri = static_cast<int>(cams[c].role);
    if (seen[ri])
      throw core::Error(camera_name(cams[c].cluster, cams[c].role) + " is given twice");
    seen[ri] = true;
    core::Camera& cam = cl.cameras[ri];
    cam.width = cams[c].width;
    cam.height = cams[c].height;
    set_lens_parameters(cam, problem.cameras[c].lens);
    const Eigen::Matrix3d rwc = problem.cameras[c].world_to_camera.transpose();
    cam.extrinsics.rotation = to_world.r * rwc;
    cam.extrinsics.translation_m = to_world.r * -(rwc * problem.cameras[c].t) + to_world.t;
  }
  for (const auto& [id, seen] : have)
    for (core::CameraRole role : core::kCameraRoles)
      if (!seen[static_cast<int>(role)])
        throw core::Error(camera_name(id, role) +
                          " has no views: every cluster needs its four cameras");
  for (auto& [id, cl] : clusters)
    out.rig.clusters.push_back(cl);
  for (const core::Cluster& cl : out.rig.clusters)
    for (core::CameraRole role : core::kCameraRoles)
      for (const CameraReport& r : reports)
        if (r.cluster == cl.id && r.role == role)
          out.cameras.push_back(r);
  io::validate_rig(out.rig, "calibrated rig");
  return out;
}

}  // namespace ti::calibration
