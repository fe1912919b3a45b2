// The original method's quality measure: the reference and the test cloud rendered with the same
// renderer (lib/render) from six views 60 degrees apart around the vertical axis, and the images
// compared: PSNR over the whole images, and over the foreground only (the pixels either image
// covers), peak 255, the mean squared error taken over R, G and B of all pixels of the six views
// together (docs/metrics.md).
//
// Both clouds are drawn with the same splat size: the settings' point spacing, or, when that is
// 0, the reference's estimated spacing, so that a test cloud is not penalised or helped by
// splats of another size.
//
// Thread-safety: pure functions.
#pragma once

#include <array>
#include <cstddef>

#include "core/point_cloud.h"
#include "render/splat_renderer.h"
#include "render/view_camera.h"

namespace ti::metrics {

// Squared differences of two images of one size.
struct ImageError {
  double sse = 0;             // sum over all pixels and channels
  std::size_t samples = 0;    // pixels x 3
  double foreground_sse = 0;  // over pixels covered in either image
  std::size_t foreground_samples = 0;
  ImageError& operator+=(const ImageError& o);
  double mse() const { return samples ? sse / double(samples) : 0; }
  double foreground_mse() const {
    return foreground_samples ? foreground_sse / double(foreground_samples) : 0;
  }
};

// Throws core::Error when the images differ in size or are malformed.
ImageError image_error(const render::Image& a, const render::Image& b);

struct RenderedQuality {
  std::array<double, 6> view_psnr_db{}, view_foreground_psnr_db{};
  double psnr_db = 0, foreground_psnr_db = 0;  // the six views together; +infinity when equal
  std::size_t foreground_pixels = 0;           // all six views
  double spacing_m = 0;                        // the point spacing both were drawn with
};

// Throws core::Error for invalid settings or camera.
RenderedQuality rendered_quality(const core::PointCloud& reference, const core::PointCloud& test,
                                 const render::RenderSettings& settings = {},
                                 const render::ViewCamera& base = {});

}  // namespace ti::metrics
