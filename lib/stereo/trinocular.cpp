#include "trinocular.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/cpu_time.h"
#include "core/error.h"

namespace ti::stereo {

namespace {

void check_image(const cv::Mat& m, int type, const core::Camera& cam, core::CameraRole role) {
  if (m.type() != type || m.cols != cam.width || m.rows != cam.height)
    throw core::Error(std::string(core::role_name(role)) + " image: expected " +
                      std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                      (type == CV_8U ? " GRAY8" : " RGB") + ", got " + std::to_string(m.cols) +
                      "x" + std::to_string(m.rows) + " with " + std::to_string(m.channels()) +
                      " channel(s)");
}

}  // namespace

TrinocularDepth::TrinocularDepth(const core::Cluster& cluster, const TrinocularOptions& options)
    : cluster_(cluster),
      options_(options),
      geometry_(make_rectified_geometry(cluster)),
      maps_(make_rectification_maps(cluster, geometry_)),
      matcher_(geometry_, options.matcher) {
  for (BackgroundModel& b : background_)
    b = BackgroundModel(options.background);
  const core::Camera& ref = cluster.camera(core::CameraRole::kReference);
  std::vector<cv::Point2d> pixels;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      pixels.emplace_back(x, y);
  const cv::Matx33d k(ref.intrinsics.fx, 0, ref.intrinsics.cx, 0, ref.intrinsics.fy,
                      ref.intrinsics.cy, 0, 0, 1);
  const auto d = ref.distortion.coefficients();
  std::vector<cv::Point2d> rays;
  cv::undistortPoints(pixels, rays, k, std::vector<double>(d.begin(), d.end()), cv::noArray(),
                      cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  reference_rays_.create(ref.height, ref.width, CV_32FC2);
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      const cv::Point2d& r = rays[std::size_t(y) * ref.width + x];
      reference_rays_.at<cv::Vec2f>(y, x) = cv::Vec2f(float(r.x), float(r.y));
    }
}

void TrinocularDepth::set_background_options(const BackgroundOptions& options) {
  options_.background = options;
  for (BackgroundModel& b : background_)
    b.set_options(options);
}

void TrinocularDepth::restart_background() {
  for (BackgroundModel& b : background_)
    b.restart();
}

TrinocularStats TrinocularDepth::process(const std::array<cv::Mat, kTripletSize>& gray,
                                         const cv::Mat& colour, core::RgbdFrame& out) {
  for (int j = 0; j < kTripletSize; ++j)
    check_image(gray[j], CV_8U, cluster_.camera(triplet_role(j)), triplet_role(j));
  check_image(colour, CV_8UC3, cluster_.camera(core::CameraRole::kColour),
              core::CameraRole::kColour);
  TrinocularStats stats;
  double t = core::thread_cpu_ms();
  auto lap = [&t](double& into) {
    const double now = core::thread_cpu_ms();
    into = now - t;
    t = now;
  };
  for (int j = 0; j < kTripletSize; ++j)
    cv::remap(gray[j], rectified_[j], maps_.map1[j], maps_.map2[j], cv::INTER_LINEAR,
              cv::BORDER_CONSTANT, cv::Scalar(0));
  lap(stats.rectify_ms);
  stats.learning = background_[0].learning();
  for (int j = 0; j < kTripletSize; ++j)
    background_[j].apply(rectified_[j], maps_.valid[j], foreground_[j]);
  lap(stats.background_ms);
  stats.match = matcher_.match(rectified_, foreground_, maps_.valid, inverse_depth_);
  lap(stats.match_ms);
  make_output(colour, out, stats);
  lap(stats.output_ms);
  return stats;
}

// Long as one piece: depth, then colour, into the caller's images from the same geometry.
void TrinocularDepth::make_output(const cv::Mat& colour, core::RgbdFrame& out,
                                  TrinocularStats& stats) {
  const core::Camera& ref = cluster_.camera(core::CameraRole::kReference);
  const core::Camera& cc = cluster_.camera(core::CameraRole::kColour);
  const int w = ref.width, h = ref.height;
  // Into the caller's images when they have the right size and type (they may wrap memory the
  // caller owns), else new ones.
  out.depth_mm.create(h, w, CV_16UC1);
  out.colour.create(h, w, CV_8UC3);
  out.depth_mm.setTo(0);
  out.colour.setTo(cv::Scalar::all(0));
  const cv::Mat& id = inverse_depth_;
  const float tol = float(2 * matcher_.inverse_depth(1) - 2 * matcher_.inverse_depth(0));

  // Depth on the reference grid: bilinear in inverse depth where the four rectified neighbours
  // agree, else the nearest one.
  for (int y = 0; y < h; ++y) {
    const cv::Vec2f* uv = maps_.reference_to_rectified.ptr<cv::Vec2f>(y);
    const float* factor = maps_.depth_factor.ptr<float>(y);
    std::uint16_t* dst = out.depth_mm.ptr<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) {
      const float u = uv[x][0], v = uv[x][1];
      // Tested before the conversion to int (u, v may be huge or NaN for rays behind the
      // rectified plane).
      if (!(u >= 0 && v >= 0 && u < float(id.cols - 1) && v < float(id.rows - 1)))
        continue;
      const int u0 = int(u), v0 = int(v);
      const float a = id.at<float>(v0, u0), b = id.at<float>(v0, u0 + 1);
      const float c = id.at<float>(v0 + 1, u0), d = id.at<float>(v0 + 1, u0 + 1);
      float inv = 0;
      const float lo = std::min(std::min(a, b), std::min(c, d));
      const float hi = std::max(std::max(a, b), std::max(c, d));
      if (lo > 0 && hi - lo <= tol) {
        const float fu = u - u0, fv = v - v0;
        inv = (a * (1 - fu) + b * fu) * (1 - fv) + (c * (1 - fu) + d * fu) * fv;
      } else {
        inv = id.at<float>(std::min(v0 + int(v - v0 >= 0.5f), id.rows - 1),
                           std::min(u0 + int(u - u0 >= 0.5f), id.cols - 1));
      }
      if (!(inv > 0))
        continue;
      const float mm = factor[x] / inv * 1000.0f;
      if (mm >= 1 && mm < 65535)
        dst[x] = std::uint16_t(std::lround(mm));
    }
  }

  // Colour: each point projected into the colour camera, with a depth buffer for visibility.
  const Eigen::Matrix3d a = cc.extrinsics.rotation.transpose() * ref.extrinsics.rotation;
  const Eigen::Vector3d b = cc.extrinsics.rotation.transpose() *
                            (ref.extrinsics.translation_m - cc.extrinsics.translation_m);
  cv::Mat& proj = projected_;  // colour pixel x, y and depth
  proj.create(h, w, CV_32FC3);
  proj.setTo(cv::Scalar(-1, -1, 0));
  colour_depth_.create(cc.height, cc.width, CV_32F);
  colour_depth_.setTo(1e9f);
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* dp = out.depth_mm.ptr<std::uint16_t>(y);
    const cv::Vec2f* ray = reference_rays_.ptr<cv::Vec2f>(y);
    cv::Vec3f* pr = proj.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      if (!dp[x])
        continue;
      ++stats.depth_pixels;
      const double z = dp[x] * 1e-3;
      const Eigen::Vector3d pc = a * Eigen::Vector3d(ray[x][0] * z, ray[x][1] * z, z) + b;
      if (!(pc.z() > 0))
        continue;
      const Eigen::Vector2d dn = cc.distort_normalised({pc.x() / pc.z(), pc.y() / pc.z()});
      const float px = float(cc.intrinsics.fx * dn.x() + cc.intrinsics.cx);
      const float py = float(cc.intrinsics.fy * dn.y() + cc.intrinsics.cy);
      if (!(px >= 0 && py >= 0 && px <= cc.width - 1 && py <= cc.height - 1))
        continue;
      pr[x] = cv::Vec3f(px, py, float(pc.z()));
      const int x0 = int(px), y0 = int(py);
      for (int yy = y0; yy <= std::min(y0 + 1, cc.height - 1); ++yy)
        for (int xx = x0; xx <= std::min(x0 + 1, cc.width - 1); ++xx) {
          float& zb = colour_depth_.at<float>(yy, xx);
          zb = std::min(zb, float(pc.z()));
        }
    }
  }
  const float occlusion = float(options_.colour_occlusion_m);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* pr = proj.ptr<cv::Vec3f>(y);
    const std::uint16_t* dp = out.depth_mm.ptr<std::uint16_t>(y);
    cv::Vec3b* dst = out.colour.ptr<cv::Vec3b>(y);
    std::vector<char>& hidden = hidden_;
    hidden.assign(std::size_t(w), 0);
    for (int x = 0; x < w; ++x) {
      if (!dp[x])
        continue;
      const float px = pr[x][0], py = pr[x][1];
      if (px < 0) {
        hidden[x] = 1;
        continue;
      }
      const int x0 = int(px), y0 = int(py);
      const int x1 = std::min(x0 + 1, cc.width - 1), y1 = std::min(y0 + 1, cc.height - 1);
      const float nearest =
          colour_depth_.at<float>(int(py + 0.5f) < cc.height ? int(py + 0.5f) : y1,
                                  int(px + 0.5f) < cc.width ? int(px + 0.5f) : x1);
      if (pr[x][2] > nearest + occlusion) {
        hidden[x] = 1;
        continue;
      }
      const float fx = px - x0, fy = py - y0;
      const cv::Vec3b& c00 = colour.at<cv::Vec3b>(y0, x0);
      const cv::Vec3b& c01 = colour.at<cv::Vec3b>(y0, x1);
      const cv::Vec3b& c10 = colour.at<cv::Vec3b>(y1, x0);
      const cv::Vec3b& c11 = colour.at<cv::Vec3b>(y1, x1);
      for (int ch = 0; ch < 3; ++ch) {
        const float v = (c00[ch] * (1 - fx) + c01[ch] * fx) * (1 - fy) +
                        (c10[ch] * (1 - fx) + c11[ch] * fx) * fy;
        dst[x][ch] = std::uint8_t(std::lround(std::clamp(v, 0.0f, 255.0f)));
      }
    }
    // Hidden points take the colour of the nearest visible point on the row.
    for (int x = 0; x < w; ++x) {
      if (!hidden[x])
        continue;
      ++stats.colour_hidden;
      for (int r = 1; r < w; ++r) {
        const int l = x - r, rr = x + r;
        if (l >= 0 && dp[l] && !hidden[l]) {
          dst[x] = dst[l];
          break;
        }
        if (rr < w && dp[rr] && !hidden[rr]) {
          dst[x] = dst[rr];
          break;
        }
        if (l < 0 && rr >= w)
          break;
      }
    }
  }
}

}  // namespace ti::stereo
