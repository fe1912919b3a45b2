#include "projection.h"

namespace ti::calibration {

LensParameters lens_parameters(const core::Camera& c) {
  LensParameters p;
  p << c.intrinsics.fx, c.intrinsics.fy, c.intrinsics.cx, c.intrinsics.cy, c.distortion.k1,
      c.distortion.k2, c.distortion.p1, c.distortion.p2;
  return p;
}

void set_lens_parameters(core::Camera& c, const LensParameters& p) {
  c.intrinsics = {p[0], p[1], p[2], p[3]};
  c.distortion = {p[4], p[5], p[6], p[7], 0.0};
}

Eigen::Vector2d project_point(const LensParameters& l, const Eigen::Vector3d& X,
                              ProjectionJacobian* jac) {
  const double fx = l[0], fy = l[1], cx = l[2], cy = l[3], k1 = l[4], k2 = l[5], p1 = l[6],
               p2 = l[7];
  const double iz = 1.0 / X.z();
  const double x = X.x() * iz, y = X.y() * iz;
  const double r2 = x * x + y * y, r4 = r2 * r2;
  const double radial = 1 + k1 * r2 + k2 * r4;
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  if (jac) {
    const double dr = k1 + 2 * k2 * r2;  // d radial / d r2
    Eigen::Matrix2d dd;                  // d (xd, yd) / d (x, y)
    dd(0, 0) = radial + 2 * x * x * dr + 2 * p1 * y + 6 * p2 * x;
    dd(0, 1) = 2 * x * y * dr + 2 * p1 * x + 2 * p2 * y;
    dd(1, 0) = 2 * x * y * dr + 2 * p1 * x + 2 * p2 * y;
    dd(1, 1) = radial + 2 * y * y * dr + 6 * p1 * y + 2 * p2 * x;
    Eigen::Matrix<double, 2, 3> dn;  // d (x, y) / d X
    dn << iz, 0, -x * iz, 0, iz, -y * iz;
    const Eigen::Matrix2d f = Eigen::Vector2d(fx, fy).asDiagonal();
    jac->point = f * dd * dn;
    jac->lens.setZero();
    jac->lens(0, 0) = xd;
    jac->lens(1, 1) = yd;
    jac->lens(0, 2) = 1;
    jac->lens(1, 3) = 1;
    jac->lens(0, 4) = fx * x * r2;
    jac->lens(1, 4) = fy * y * r2;
    jac->lens(0, 5) = fx * x * r4;
    jac->lens(1, 5) = fy * y * r4;
    jac->lens(0, 6) = fx * 2 * x * y;
    jac->lens(1, 6) = fy * (r2 + 2 * y * y);
    jac->lens(0, 7) = fx * (r2 + 2 * x * x);
    jac->lens(1, 7) = fy * 2 * x * y;
  }
  return {fx * xd + cx, fy * yd + cy};
}

}  // namespace ti::calibration
