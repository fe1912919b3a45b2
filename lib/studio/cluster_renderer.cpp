#include "cluster_renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "procedural.h"

namespace ti::studio {

namespace {

inline std::uint8_t to_u8(float v) {
  v = v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v);
  return std::uint8_t(int(v + 0.5f));  // round half up; v >= 0
}

inline std::uint16_t depth_mm(float inv_z) {
  const float mm = 1000.0f / inv_z;
  return mm >= 65535.0f ? 65535 : std::uint16_t(int(mm + 0.5f));
}

// Approximately N(0, 1) from the four bytes of a 32-bit word (Irwin-Hall, n = 4).
inline float gauss_from(std::uint32_t bits) {
  const int s =
      int(bits & 255) + int((bits >> 8) & 255) + int((bits >> 16) & 255) + int(bits >> 24);
  return float(s - 510) * (1.0f / 147.8f);
}

}  // namespace

LitBody light_body(const BodyMesh& body, const PosedBody& posed, const Lighting& lighting) {
  LitBody lit;
  const std::size_t n = body.albedo.size();
  lit.rgb.resize(n);
  lit.gray.resize(n);
  const float drift = Lighting::drift(posed.t_s);
  for (std::size_t v = 0; v < n; ++v) {
    const float e = lighting.irradiance(posed.normals[v]) * drift;
    const auto& a = body.albedo[v];
    lit.rgb[v] = {a[0] * e, a[1] * e, a[2] * e};
    lit.gray[v] = {0.299f * lit.rgb[v][0] + 0.587f * lit.rgb[v][1] + 0.114f * lit.rgb[v][2]};
  }
  return lit;
}

ClusterRenderer::ClusterRenderer(const core::Cluster& cluster, Lighting lighting,
                                 std::uint64_t seed, NoiseOptions noise)
    : cluster_(cluster), lighting_(std::move(lighting)), seed_(seed), noise_(noise) {
  for (core::CameraRole role : core::kCameraRoles) {
    const core::Camera& cam = cluster_.camera(role);
    const int w = cam.width, h = cam.height;
    CameraState s{Projector(cam), {}, {}, {}, {}};
    // Ray directions of every pixel: undistort all pixel centres at once.
    std::vector<cv::Point2f> pixels;
    pixels.reserve(std::size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        pixels.emplace_back(float(x), float(y));
    const cv::Matx33d k(cam.intrinsics.fx, 0, cam.intrinsics.cx, 0, cam.intrinsics.fy,
                        cam.intrinsics.cy, 0, 0, 1);
    const auto d = cam.distortion.coefficients();
    std::vector<cv::Point2f> normalised;
    cv::undistortPoints(
        pixels, normalised, k, std::vector<double>(d.begin(), d.end()), cv::noArray(),
        cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-9));
    s.background_rgb.resize(pixels.size());
    s.background_gray.resize(pixels.size());
    s.vignette.resize(pixels.size());
    const double corner2 = std::pow(std::max(cam.intrinsics.cx, w - 1 - cam.intrinsics.cx), 2) +
                           std::pow(std::max(cam.intrinsics.cy, h - 1 - cam.intrinsics.cy), 2);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d dir =
          (cam.extrinsics.rotation * Eigen::Vector3d(normalised[i].x, normalised[i].y, 1))
              .normalized();
      const auto hit = trace_room(cam.extrinsics.translation_m, dir, lighting_);
      const Eigen::Vector3d c = hit ? hit->rgb : Eigen::Vector3d(20, 20, 20);
      s.background_rgb[i] = {float(c[0]), float(c[1]), float(c[2])};
      s.background_gray[i] = float(0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]);
      const double dx = pixels[i].x - cam.intrinsics.cx, dy = pixels[i].y - cam.intrinsics.cy;
      s.vignette[i] = float(1.0 - 0.18 * (dx * dx + dy * dy) / corner2);
    }
    // Sensor gains: the monochrome cameras differ by a few percent; the colour camera has its
    // own white balance.
    const int ri = static_cast<int>(role);
    static constexpr float kGray[3] = {1.0f, 1.04f, 0.97f};
    s.gain = role == core::CameraRole::kColour
                 ? std::array<float, 3>{0.97f, 0.94f, 0.9f}
                 : std::array<float, 3>{kGray[ri], kGray[ri], kGray[ri]};
    cameras_.push_back(std::move(s));
  }
}

ClusterImages ClusterRenderer::render(const BodyMesh& body, const PosedBody& posed,
                                      const LitBody& lit, std::uint64_t frame_key,
                                      bool with_true_depth, bool colour_only) {
  return compose(&body, posed, lit, posed.t_s, frame_key, with_true_depth, colour_only);
}

ClusterImages ClusterRenderer::render_empty(double t_s, std::uint64_t frame_key,
                                            bool with_true_depth) {
  return compose(nullptr, PosedBody{}, LitBody{}, t_s, frame_key, with_true_depth, false);
}

ClusterImages ClusterRenderer::compose(const BodyMesh* body, const PosedBody& posed,
                                       const LitBody& lit, double t_s, std::uint64_t frame_key,
                                       bool with_true_depth, bool colour_only) {
  ClusterImages out;
  // The light level drifts for the room as for the performer (whose lit colours include it).
  const float drift = Lighting::drift(t_s);
  for (int ri = 0; ri < core::kCamerasPerCluster; ++ri) {
    const core::CameraRole role = core::kCameraRoles[ri];
    if (colour_only && role != core::CameraRole::kColour)
      continue;
    CameraState& s = cameras_[ri];
    const int w = s.projector.camera().width, h = s.projector.camera().height;
    const std::size_t npx = std::size_t(w) * h;
    if (body)
      s.projector.project(posed.positions, projected_);
    const std::uint64_t base =
        mix64(seed_ ^ mix64(std::uint64_t(cluster_.id) * 8 + std::uint64_t(ri) + 1) ^
              mix64(frame_key + 0x632BE59BD9B4E019ull));
    const bool noisy = noise_.enabled;
    if (role != core::CameraRole::kColour) {
      gray_target_.reset(w, h);
      if (body)
        rasterize<1>(projected_, body->triangles, lit.gray, gray_target_);
      cv::Mat img(h, w, CV_8UC1);
      std::uint8_t* dst = img.ptr<std::uint8_t>();
      const float sigma = float(noise_.gray_sigma);
      const float gain = s.gain[0];  // the light drift is already in the lit colours
      for (std::size_t i = 0; i < npx; ++i) {
        const float v = gray_target_.inv_z[i] > 0 ? gray_target_.attributes[i][0]
                                                  : s.background_gray[i] * drift;
        float val = v * s.vignette[i] * gain;
        if (noisy)
          val += sigma * gauss_from(std::uint32_t(mix64(base + i)));
        dst[i] = to_u8(val);
      }
      out.gray[ri] = img;
      if (role == core::CameraRole::kReference && with_true_depth) {
        cv::Mat depth(h, w, CV_16UC1);
        std::uint16_t* dp = depth.ptr<std::uint16_t>();
        for (std::size_t i = 0; i < npx; ++i) {
          const float iz = gray_target_.inv_z[i];
          dp[i] = iz > 0 ? depth_mm(iz) : 0;
        }
        out.true_depth_mm = depth;
      }
    } else {
      rgb_target_.reset(w, h);
      if (body)
        rasterize<3>(projected_, body->triangles, lit.rgb, rgb_target_);
      cv::Mat img(h, w, CV_8UC3);
      std::uint8_t* dst = img.ptr<std::uint8_t>();
      const float sigma = float(noise_.colour_sigma);
      for (std::size_t i = 0; i < npx; ++i) {
        const bool fg = rgb_target_.inv_z[i] > 0;
        const auto& v = fg ? rgb_target_.attributes[i] : s.background_rgb[i];
        const float k = fg ? 1.0f : drift;
        float n[3] = {0, 0, 0};
        if (noisy) {
          const std::uint64_t b1 = mix64(base + i), b2 = mix64(~base + i);
          n[0] = sigma * gauss_from(std::uint32_t(b1));
          n[1] = sigma * gauss_from(std::uint32_t(b1 >> 32));
          n[2] = sigma * gauss_from(std::uint32_t(b2));
        }
        for (int ch = 0; ch < 3; ++ch)
          dst[3 * i + ch] = to_u8(v[ch] * k * s.vignette[i] * s.gain[ch] + n[ch]);
      }
      out.colour = img;
    }
  }
  return out;
}

core::RgbdFrame ClusterRenderer::render_truth(const BodyMesh& body, const PosedBody& posed,
                                              const LitBody& lit) {
  return compose_truth(&body, posed, lit, posed.t_s);
}

core::RgbdFrame ClusterRenderer::render_truth_empty(double t_s) {
  return compose_truth(nullptr, PosedBody{}, LitBody{}, t_s);
}

core::RgbdFrame ClusterRenderer::compose_truth(const BodyMesh* body, const PosedBody& posed,
                                               const LitBody& lit, double t_s) {
  CameraState& s = cameras_[0];
  const int w = s.projector.camera().width, h = s.projector.camera().height;
  rgb_target_.reset(w, h);
  if (body) {
    s.projector.project(posed.positions, projected_);
    rasterize<3>(projected_, body->triangles, lit.rgb, rgb_target_);
  }
  core::RgbdFrame f(w, h);
  const float drift = Lighting::drift(t_s);
  std::uint16_t* dp = f.depth_mm.ptr<std::uint16_t>();
  std::uint8_t* cp = f.colour.ptr<std::uint8_t>();
  for (std::size_t i = 0; i < std::size_t(w) * h; ++i) {
    const float iz = rgb_target_.inv_z[i];
    const auto& v = iz > 0 ? rgb_target_.attributes[i] : s.background_rgb[i];
    dp[i] = iz > 0 ? depth_mm(iz) : 0;
    const float k = iz > 0 ? 1.0f : drift;
    for (int ch = 0; ch < 3; ++ch)
      cp[3 * i + ch] = to_u8(v[ch] * k);
  }
  return f;
}

}  // namespace ti::studio
