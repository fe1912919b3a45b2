#include "rendered_quality.h"

#include <string>

#include "cloud_quality.h"
#include "core/error.h"

namespace ti::metrics {

ImageError& ImageError::operator+=(const ImageError& o) {
  sse += o.sse;
  samples += o.samples;
  foreground_sse += o.foreground_sse;
  foreground_samples += o.foreground_samples;
  return *this;
}

ImageError image_error(const render::Image& a, const render::Image& b) {
  const std::size_t pixels = std::size_t(a.width) * std::size_t(a.height);
  if (a.width != b.width || a.height != b.height)
    throw core::Error("image error: images of " + std::to_string(a.width) + "x" +
                      std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                      std::to_string(b.height));
  if (a.rgb.size() != 3 * pixels || b.rgb.size() != 3 * pixels || a.depth_m.size() != pixels ||
      b.depth_m.size() != pixels)
    throw core::Error("image error: an image's buffers do not match its size");
  ImageError e;
  e.samples = 3 * pixels;
  for (std::size_t i = 0; i < pixels; ++i) {
    double s = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = double(a.rgb[3 * i + c]) - double(b.rgb[3 * i + c]);
      s += d * d;
    }
    e.sse += s;
    if (a.covered(i) || b.covered(i)) {
      e.foreground_sse += s;
      e.foreground_samples += 3;
    }
  }
  return e;
}

RenderedQuality rendered_quality(const core::PointCloud& reference, const core::PointCloud& test,
                                 const render::RenderSettings& settings,
                                 const render::ViewCamera& base) {
  render::validate(settings);
  render::RenderSettings s = settings;
  if (!(s.point_spacing_m > 0))
    s.point_spacing_m = render::estimate_point_spacing(reference);
  if (!(s.point_spacing_m > 0))
    s.point_spacing_m = render::estimate_point_spacing(test);
  if (!(s.point_spacing_m > 0))
    s.point_spacing_m = 0.005;  // both (nearly) empty: any size draws the few points alike
  RenderedQuality q;
  q.spacing_m = s.point_spacing_m;
  const auto views = render::six_views(base);
  render::Image a, b;
  ImageError all;
  for (std::size_t v = 0; v < views.size(); ++v) {
    render::render_cloud(reference, views[v], s, a);
    render::render_cloud(test, views[v], s, b);
    const ImageError e = image_error(a, b);
    q.view_psnr_db[v] = psnr_db(e.mse(), 255);
    q.view_foreground_psnr_db[v] = psnr_db(e.foreground_mse(), 255);
    q.foreground_pixels += e.foreground_samples / 3;
    all += e;
  }
  q.psnr_db = psnr_db(all.mse(), 255);
  q.foreground_psnr_db = psnr_db(all.foreground_mse(), 255);
  return q;
}

}  // namespace ti::metrics
