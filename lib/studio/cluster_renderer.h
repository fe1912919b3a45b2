// Renders what one cluster of the virtual rig sees: three GRAY8 images, one RGB image, and the
// ground truth (the reference camera's true depth, and the true colour seen from the reference
// camera).
//
// Image formation per camera: the performer (z-buffered, per-vertex Lambertian shading under
// the studio lights) over the pre-rendered static room, times the lens's vignetting and the
// sensor's gain (cameras differ a little, and the light level drifts slowly), plus Gaussian
// sensor noise (sigma in grey levels) from a counter-based hash of (seed, cluster, camera,
// frame key, pixel): the same inputs give the same bytes, in any order and on any thread.
// Monochrome cameras see the luminance of the colour (Rec. 601 weights).
//
// Ground truth: depth in millimetres along the reference camera's z where the performer is
// (0 elsewhere: the room is background); truth colour is the noise-free colour the reference
// camera would see, room included.
//
// Thread-safety: construction is expensive (the room is ray-traced once per camera); render()
// uses per-instance scratch buffers, so one instance must not render on two threads at once.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "body.h"
#include "core/chess_board.h"
#include "core/rgbd_frame.h"
#include "core/rig.h"
#include "performer.h"
#include "rasterizer.h"
#include "room.h"

namespace ti::studio {

struct NoiseOptions {
  double gray_sigma = 2.0;    // grey levels
  double colour_sigma = 2.5;  // per channel
  bool enabled = true;
};

// Per-vertex lit colour of a posed body, shared by every camera that renders the same moment.
struct LitBody {
  std::vector<std::array<float, 3>> rgb;  // 0..255 (may exceed before clamping)
  std::vector<std::array<float, 1>> gray;
};
LitBody light_body(const BodyMesh& body, const PosedBody& posed, const Lighting& lighting);

struct ClusterImages {
  std::array<cv::Mat, 3> gray;  // reference, second, third: CV_8UC1
  cv::Mat colour;               // CV_8UC3, RGB
  cv::Mat true_depth_mm;        // CV_16UC1, reference camera; empty unless asked for
};

class ClusterRenderer {
 public:
  ClusterRenderer(const core::Cluster& cluster, Lighting lighting, std::uint64_t seed,
                  NoiseOptions noise = {});

  const core::Cluster& cluster() const { return cluster_; }

  // The camera images at the moment `posed` (lit as `lit`), with sensor noise keyed by
  // `frame_key` (e.g. the timestamp in nanoseconds). `colour_only` renders just the colour
  // camera (the grey images stay empty).
  ClusterImages render(const BodyMesh& body, const PosedBody& posed, const LitBody& lit,
                       std::uint64_t frame_key, bool with_true_depth, bool colour_only = false);

  // The same cameras at time `t_s` with nobody in the studio: a background plate (the room,
  // lights, vignetting, gains and sensor noise as in render()). True depth, when asked for, is
  // all 0.
  ClusterImages render_empty(double t_s, std::uint64_t frame_key, bool with_true_depth);

  // The same cameras with a chessboard in the studio instead of the performer (a calibration
  // capture, docs/calibration.md): the board at `board_to_world`, matte, lit by the studio
  // lights, its back plain grey, over the room, with vignetting, gains and sensor noise as in
  // render(). A pixel the board's edges cross is the mean of 4 x 4 samples, as a sensor
  // integrates over its pixel. True depth, when asked for, is the board's.
  ClusterImages render_board(const core::ChessBoard& board, const Eigen::Isometry3d& board_to_world,
                             double t_s, std::uint64_t frame_key, bool with_true_depth);

  // Ground truth registered to the reference camera: true depth (performer only) and
  // noise-free colour.
  core::RgbdFrame render_truth(const BodyMesh& body, const PosedBody& posed, const LitBody& lit);
  // The same with nobody in the studio at time `t_s`: no depth, the noise-free room.
  core::RgbdFrame render_truth_empty(double t_s);

 private:
  struct BoardScene {
    const core::ChessBoard& board;
    Eigen::Isometry3d board_to_world;
  };
  // render(), render_empty() and render_board(): `body` null = no performer; `board` null = no
  // board.
  ClusterImages compose(const BodyMesh* body, const PosedBody& posed, const LitBody& lit,
                        double t_s, std::uint64_t frame_key, bool with_true_depth, bool colour_only,
                        const BoardScene* board = nullptr);

  core::RgbdFrame compose_truth(const BodyMesh* body, const PosedBody& posed, const LitBody& lit,
                                double t_s);

  struct CameraState {
    Projector projector;
    std::vector<std::array<float, 3>> background_rgb;  // lit room, 0..255
    std::vector<float> background_gray;
    std::vector<float> vignette;
    std::array<float, 3> gain;  // per channel (monochrome: all equal)
    // World directions (camera z = 1) of the rays through the pixel corners, (w + 1) x (h + 1),
    // corner (x, y) at pixel position (x - 0.5, y - 0.5); filled on the first board render.
    std::vector<Eigen::Vector3f> corner_rays;
  };
  // Draws the board into `target` (inv_z > 0 where it covers the pixel, the attribute the
  // pixel's value, background mixed in at the board's edges).
  template <int C>
  void draw_board(CameraState& s, const BoardScene& scene, float drift, RasterTarget<C>& target);
  core::Cluster cluster_;
  Lighting lighting_;
  std::uint64_t seed_;
  NoiseOptions noise_;
  std::vector<CameraState> cameras_;
  Projected projected_;
  RasterTarget<1> gray_target_;
  RasterTarget<3> rgb_target_;
};

}  // namespace ti::studio
