#include "bundle_adjustment.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace ti::calibration {

namespace {

constexpr int kCam = 14;  // rotation 3, translation 3, lens 8
constexpr int kBoard = 6;
using CamMatrix = Eigen::Matrix<double, kCam, kCam>;
using CamVector = Eigen::Matrix<double, kCam, 1>;
using BoardMatrix = Eigen::Matrix<double, kBoard, kBoard>;
using BoardVector = Eigen::Matrix<double, kBoard, 1>;
using CrossMatrix = Eigen::Matrix<double, kCam, kBoard>;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d exp_rotation(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15)
    return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Huber: the cost of a residual of norm e, and the weight of its square in the normal equations.
double huber_cost(double e2, double delta) {
  const double e = std::sqrt(e2);
  return e <= delta ? e2 : 2 * delta * e - delta * delta;
}
double huber_weight(double e2, double delta) {
  const double e = std::sqrt(e2);
  return e <= delta ? 1.0 : delta / e;
}

struct Normal {
  std::vector<CamMatrix> u;
  std::vector<CamVector> gc;
  std::vector<BoardMatrix> v;
  std::vector<BoardVector> gb;
  std::vector<CrossMatrix> w;  // per view
  double cost = 0, squared = 0;
  long count = 0;
};

// Cost (and, with `normal`, the normal equations) of the problem's current estimate.
double evaluate(const BundleProblem& p, double delta, Normal* normal, double* squared,
                long* count) {
  if (normal) {
    normal->u.assign(p.cameras.size(), CamMatrix::Zero());
    normal->gc.assign(p.cameras.size(), CamVector::Zero());
    normal->v.assign(p.boards.size(), BoardMatrix::Zero());
    normal->gb.assign(p.boards.size(), BoardVector::Zero());
    normal->w.assign(p.views.size(), CrossMatrix::Zero());
  }
  double cost = 0, sq = 0;
  long n = 0;
  ProjectionJacobian pj;
  for (std::size_t vi = 0; vi < p.views.size(); ++vi) {
    const BoardView& view = p.views[vi];
    const AdjustedCamera& cam = p.cameras[view.camera];
    const AdjustedBoard& board = p.boards[view.board];
    for (std::size_t k = 0; k < view.pixels.size(); ++k) {
      const Eigen::Vector3d rb = board.board_to_world * p.points[k];
      const Eigen::Vector3d xw = rb + board.t;
      const Eigen::Vector3d rc = cam.world_to_camera * xw;
      const Eigen::Vector3d xc = rc + cam.t;
      if (xc.z() < 1e-3)
        continue;  // behind the camera: no information (does not happen after a sane start)
      const Eigen::Vector2d r =
          project_point(cam.lens, xc, normal ? &pj : nullptr) - view.pixels[k];
      const double e2 = r.squaredNorm();
      cost += huber_cost(e2, delta);
      sq += e2;
      ++n;
      if (!normal)
        continue;
      const double wt = huber_weight(e2, delta);
      Eigen::Matrix<double, 2, kCam> jc;
      jc.block<2, 3>(0, 0) = pj.point * -skew(rc);
      jc.block<2, 3>(0, 3) = pj.point;
      jc.block<2, 8>(0, 6) = pj.lens;
      normal->u[view.camera].noalias() += wt * jc.transpose() * jc;
      normal->gc[view.camera].noalias() += wt * jc.transpose() * r;
      if (!board.fixed) {
        Eigen::Matrix<double, 2, kBoard> jb;
        const Eigen::Matrix<double, 2, 3> pr = pj.point * cam.world_to_camera;
        jb.block<2, 3>(0, 0) = pr * -skew(rb);
        jb.block<2, 3>(0, 3) = pr;
        normal->v[view.board].noalias() += wt * jb.transpose() * jb;
        normal->gb[view.board].noalias() += wt * jb.transpose() * r;
        normal->w[vi].noalias() += wt * jc.transpose() * jb;
      }
    }
  }
  if (squared)
    *squared = sq;
  if (count)
    *count = n;
  return cost;
}

}  // namespace

std::vector<double> reprojection_errors(const BundleProblem& p, const BoardView& view) {
  std::vector<double> out;
  const AdjustedCamera& cam = p.cameras[view.camera];
  const AdjustedBoard& board = p.boards[view.board];
  for (std::size_t k = 0; k < view.pixels.size(); ++k) {
    const Eigen::Vector3d xc =
        cam.world_to_camera * (board.board_to_world * p.points[k] + board.t) + cam.t;
    out.push_back(xc.z() < 1e-3 ? 1e9 : (project_point(cam.lens, xc) - view.pixels[k]).norm());
  }
  return out;
}

// Long as one piece: one Levenberg-Marquardt loop whose steps share the damping and the blocks.
BundleReport bundle_adjust(BundleProblem& p, const BundleOptions& o) {
  for (const BoardView& v : p.views)
    if (v.camera < 0 || v.camera >= int(p.cameras.size()) || v.board < 0 ||
        v.board >= int(p.boards.size()) || v.pixels.size() != p.points.size())
      throw core::Error("bundle adjustment: a view names a camera or board that does not exist");
  const int nc = int(p.cameras.size());
  std::vector<std::vector<int>> views_of_board(p.boards.size());
  for (std::size_t vi = 0; vi < p.views.size(); ++vi)
    views_of_board[p.views[vi].board].push_back(int(vi));

  BundleReport report;
  Normal normal;
  double squared = 0;
  long count = 0;
  double cost = evaluate(p, o.huber_px, &normal, &squared, &count);
  report.initial_rms_px = count ? std::sqrt(squared / count) : 0;
  double lambda = 1e-4;
  for (int it = 0; it < o.max_iterations; ++it) {
    report.iterations = it + 1;
    // Damped blocks, the reduced camera system, and its solution.
    std::vector<BoardMatrix> v_inv(p.boards.size());
    for (std::size_t b = 0; b < p.boards.size(); ++b) {
      if (p.boards[b].fixed || views_of_board[b].empty())
        continue;
      BoardMatrix vb = normal.v[b];
      vb.diagonal() += lambda * normal.v[b].diagonal() + BoardVector::Constant(1e-12);
      v_inv[b] = vb.ldlt().solve(BoardMatrix::Identity());
    }
    Eigen::MatrixXd s = Eigen::MatrixXd::Zero(nc * kCam, nc * kCam);
    Eigen::VectorXd rhs(nc * kCam);
    for (int c = 0; c < nc; ++c) {
      CamMatrix uc = normal.u[c];
      uc.diagonal() += lambda * normal.u[c].diagonal() + CamVector::Constant(1e-12);
      s.block<kCam, kCam>(c * kCam, c * kCam) = uc;
      rhs.segment<kCam>(c * kCam) = -normal.gc[c];
    }
    for (std::size_t b = 0; b < p.boards.size(); ++b) {
      if (p.boards[b].fixed)
        continue;
      for (int v1 : views_of_board[b]) {
        const int c1 = p.views[v1].camera;
        const CrossMatrix wv = normal.w[v1] * v_inv[b];
        rhs.segment<kCam>(c1 * kCam) += wv * normal.gb[b];
        for (int v2 : views_of_board[b]) {
          const int c2 = p.views[v2].camera;
          s.block<kCam, kCam>(c1 * kCam, c2 * kCam) -= wv * normal.w[v2].transpose();
        }
      }
    }
    const Eigen::VectorXd dc = s.ldlt().solve(rhs);
    const std::vector<AdjustedCamera> old_cameras = p.cameras;
    const std::vector<AdjustedBoard> old_boards = p.boards;
    for (int c = 0; c < nc; ++c) {
      AdjustedCamera& cam = p.cameras[c];
      const CamVector d = dc.segment<kCam>(c * kCam);
      cam.world_to_camera = exp_rotation(d.segment<3>(0)) * cam.world_to_camera;
      cam.t += d.segment<3>(3);
      cam.lens += d.segment<8>(6);
    }
    for (std::size_t b = 0; b < p.boards.size(); ++b) {
      if (p.boards[b].fixed || views_of_board[b].empty())
        continue;
      BoardVector g = -normal.gb[b];
      for (int vi : views_of_board[b])
        g -= normal.w[vi].transpose() * dc.segment<kCam>(p.views[vi].camera * kCam);
      const BoardVector d = v_inv[b] * g;
      AdjustedBoard& board = p.boards[b];
      board.board_to_world = exp_rotation(d.segment<3>(0)) * board.board_to_world;
      board.t += d.segment<3>(3);
    }
    const double trial_cost = evaluate(p, o.huber_px, nullptr, nullptr, nullptr);
    if (std::isfinite(trial_cost) && trial_cost < cost) {
      const bool converged = cost - trial_cost < o.relative_tolerance * cost;
      cost = evaluate(p, o.huber_px, &normal, &squared, &count);
      lambda = std::max(lambda / 3, 1e-9);
      if (converged)
        break;
    } else {
      p.cameras = old_cameras;
      p.boards = old_boards;
      lambda *= 8;
      if (lambda > 1e8)
        break;
    }
  }
  // Keep the rotations orthonormal after many small updates.
  for (AdjustedCamera& c : p.cameras)
    c.world_to_camera = Eigen::Quaterniond(c.world_to_camera).normalized().toRotationMatrix();
  for (AdjustedBoard& b : p.boards)
    b.board_to_world = Eigen::Quaterniond(b.board_to_world).normalized().toRotationMatrix();
  evaluate(p, o.huber_px, nullptr, &squared, &count);
  report.final_rms_px = count ? std::sqrt(squared / count) : 0;
  return report;
}

}  // namespace ti::calibration
