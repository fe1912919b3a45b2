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

// The normalised (undistorted, z = 1) image coordinates of `pixels` of `cam`, all at once.
std::vector<cv::Point2f> normalised_points(const core::Camera& cam,
                                           const std::vector<cv::Point2f>& pixels) {
  const cv::Matx33d k(cam.intrinsics.fx, 0, cam.intrinsics.cx, 0, cam.intrinsics.fy,
                      cam.intrinsics.cy, 0, 0, 1);
  const auto d = cam.distortion.coefficients();
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(pixels, normalised, k, std::vector<double>(d.begin(), d.end()), cv::noArray(),
                      cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-9));
  return normalised;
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
    CameraState s{Projector(cam), {}, {}, {}, {}, {}};
    // Ray directions of every pixel: undistort all pixel centres at once.
    std::vector<cv::Point2f> pixels;
    pixels.reserve(std::size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        pixels.emplace_back(float(x), float(y));
    const std::vector<cv::Point2f> normalised = normalised_points(cam, pixels);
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

ClusterImages ClusterRenderer::render_board(const core::ChessBoard& board,
                                            const Eigen::Isometry3d& board_to_world, double t_s,
                                            std::uint64_t frame_key, bool with_true_depth) {
  const BoardScene scene{board, board_to_world};
  return compose(nullptr, PosedBody{}, LitBody{}, t_s, frame_key, with_true_depth, false, &scene);
}

// Long as one piece: one rasterisation of the board (corner rays, their hits, every pixel).
template <int C>
void ClusterRenderer::draw_board(CameraState& s, const BoardScene& scene, float drift,
                                 RasterTarget<C>& target) {
  const core::Camera& cam = s.projector.camera();
  const int w = cam.width, h = cam.height;
  const int stride = w + 1;
  if (s.corner_rays.empty()) {
    std::vector<cv::Point2f> corners;
    corners.reserve(std::size_t(stride) * (h + 1));
    for (int y = 0; y <= h; ++y)
      for (int x = 0; x <= w; ++x)
        corners.emplace_back(float(x) - 0.5f, float(y) - 0.5f);
    const std::vector<cv::Point2f> normalised = normalised_points(cam, corners);
    const Eigen::Matrix3f r = cam.extrinsics.rotation.cast<float>();
    s.corner_rays.resize(normalised.size());
    for (std::size_t i = 0; i < normalised.size(); ++i)
      s.corner_rays[i] = r * Eigen::Vector3f(normalised[i].x, normalised[i].y, 1.0f);
  }
  const Eigen::Matrix3d& rb = scene.board_to_world.linear();
  const Eigen::Vector3f ex = rb.col(0).cast<float>(), ey = rb.col(1).cast<float>();
  const Eigen::Vector3f n = rb.col(2).cast<float>();  // into the board
  const Eigen::Vector3f origin =
      (scene.board_to_world.translation() - cam.extrinsics.translation_m).cast<float>();
  const float plane = n.dot(origin);
  // Matte paper: black and white print on the face (which faces -n), grey card on the back.
  const float front_e = lighting_.irradiance(-n) * drift, back_e = lighting_.irradiance(n) * drift;
  const float value_of[3] = {22.0f * front_e, 215.0f * front_e, 120.0f * back_e};
  struct Hit {
    int cls;  // -1 nothing, 0 black, 1 white, 2 the back
    float depth;
  };
  const auto cast = [&](const Eigen::Vector3f& dir) -> Hit {
    const float dn = n.dot(dir);
    if (std::abs(dn) < 1e-7f)
      return {-1, 0};
    const float t = plane / dn;  // camera z of the hit: dir has camera z = 1
    if (t <= 0)
      return {-1, 0};
    const Eigen::Vector3f q = t * dir - origin;
    const int c = scene.board.colour_at(q.dot(ex), q.dot(ey));
    if (c < 0)
      return {-1, 0};
    return {dn > 0 ? c : 2, t};
  };
  std::vector<Hit> corner_hits(s.corner_rays.size());
  for (std::size_t i = 0; i < corner_hits.size(); ++i)
    corner_hits[i] = cast(s.corner_rays[i]);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t c00 = std::size_t(y) * stride + x, c10 = c00 + 1, c01 = c00 + stride,
                        c11 = c01 + 1;
      const int cls = corner_hits[c00].cls;
      const bool uniform =
          corner_hits[c10].cls == cls && corner_hits[c01].cls == cls && corner_hits[c11].cls == cls;
      if (uniform && cls < 0)
        continue;
      const std::size_t i = std::size_t(y) * w + x;
      std::array<float, C> background;
      if constexpr (C == 1)
        background = {s.background_gray[i] * drift};
      else
        background = {s.background_rgb[i][0] * drift, s.background_rgb[i][1] * drift,
                      s.background_rgb[i][2] * drift};
      float board_sum = 0, depth = 0;
      int hits = 0;
      if (uniform) {
        board_sum = value_of[cls];
        hits = 1;
        depth = (corner_hits[c00].depth + corner_hits[c10].depth + corner_hits[c01].depth +
                 corner_hits[c11].depth) /
                4;
      } else {
        const Eigen::Vector3f &r00 = s.corner_rays[c00], &r10 = s.corner_rays[c10],
                              &r01 = s.corner_rays[c01], &r11 = s.corner_rays[c11];
        for (int sy = 0; sy < 4; ++sy)
          for (int sx = 0; sx < 4; ++sx) {
            const float fx = (sx + 0.5f) / 4, fy = (sy + 0.5f) / 4;
            const Eigen::Vector3f dir =
                (1 - fy) * ((1 - fx) * r00 + fx * r10) + fy * ((1 - fx) * r01 + fx * r11);
            const Hit hit = cast(dir);
            if (hit.cls < 0)
              continue;
            board_sum += value_of[hit.cls];
            depth += hit.depth;
            ++hits;
          }
        if (hits == 0)
          continue;
        depth /= hits;
        const float coverage = hits / 16.0f;
        board_sum /= hits;
        for (int ch = 0; ch < C; ++ch)
          background[ch] = coverage * board_sum + (1 - coverage) * background[ch];
      }
      if (uniform)
        background.fill(board_sum);
      target.inv_z[i] = 1.0f / depth;
      target.attributes[i] = background;
    }
}

ClusterImages ClusterRenderer::compose(const BodyMesh* body, const PosedBody& posed,
                                       const LitBody& lit, double t_s, std::uint64_t frame_key,
                                       bool with_true_depth, bool colour_only,
                                       const BoardScene* board) {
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
      if (board)
        draw_board<1>(s, *board, drift, gray_target_);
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
      if (board)
        draw_board<3>(s, *board, drift, rgb_target_);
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
