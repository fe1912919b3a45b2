// The camera model of the rig file (pinhole, OpenCV's k1 k2 p1 p2 distortion; k3 is kept at 0
// by the calibration) with its derivatives, for the bundle adjustment.
//
// Thread-safety: pure functions.
#pragma once

#include <Eigen/Core>

#include "core/camera.h"

namespace ti::calibration {

// fx fy cx cy k1 k2 p1 p2.
using LensParameters = Eigen::Matrix<double, 8, 1>;

LensParameters lens_parameters(const core::Camera& camera);
void set_lens_parameters(core::Camera& camera, const LensParameters& lens);

struct ProjectionJacobian {
  Eigen::Matrix<double, 2, 3> point;  // d pixel / d camera-frame point
  Eigen::Matrix<double, 2, 8> lens;   // d pixel / d LensParameters
};

// Camera-frame point (z > 0) -> distorted pixel; the derivatives when `jacobian` is given.
Eigen::Vector2d project_point(const LensParameters& lens, const Eigen::Vector3d& camera_point,
                              ProjectionJacobian* jacobian = nullptr);

}  // namespace ti::calibration
