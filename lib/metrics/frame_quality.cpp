#include "frame_quality.h"

#include <cmath>

namespace ti::metrics {
namespace {

bool has_finite_point(const core::PointCloud& c) {
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.position(i).allFinite())
      return true;
  return false;
}

}  // namespace

FrameQuality compare_frame(const core::PointCloud& reference, const core::PointCloud& test,
                           const CompareOptions& options) {
  FrameQuality q;
  q.reference_points = reference.size();
  q.test_points = test.size();
  if (options.rendered)
    q.rendered = rendered_quality(reference, test, options.render, options.camera);
  if (options.geometry && has_finite_point(reference) && has_finite_point(test))
    q.geometry = cloud_quality(reference, test, options.peak_m);
  return q;
}

void QualitySummary::Figure::add(double value) {
  ++frames;
  if (std::isinf(value) && value > 0) {
    ++infinite;
    return;
  }
  const std::size_t finite = frames - infinite;
  mean += (value - mean) / double(finite);
  min = std::min(min, value);
}

void QualitySummary::add(const FrameQuality& f) {
  ++frames;
  reference_points_mean += (double(f.reference_points) - reference_points_mean) / double(frames);
  test_points_mean += (double(f.test_points) - test_points_mean) / double(frames);
  if (f.rendered) {
    psnr_db.add(f.rendered->psnr_db);
    foreground_psnr_db.add(f.rendered->foreground_psnr_db);
  }
  if (f.geometry) {
    d1_psnr_db.add(f.geometry->d1_psnr_db);
    luma_psnr_db.add(f.geometry->luma_psnr_db);
    rgb_psnr_db.add(f.geometry->rgb_psnr_db);
    mean_distance_mm.add(1e3 * f.geometry->test_to_reference.mean_distance_m);
    p95_distance_mm.add(1e3 * f.geometry->test_to_reference.p95_distance_m);
  }
  if (f.fidelity) {
    fidelity_psnr_db.add(f.fidelity->rendered.psnr_db);
    fidelity_foreground_psnr_db.add(f.fidelity->rendered.foreground_psnr_db);
    surface_mean_mm.add(1e3 * f.fidelity->distance.mean_m);
    surface_p95_mm.add(1e3 * f.fidelity->distance.p95_m);
  }
  if (f.reference_fidelity) {
    reference_fidelity_psnr_db.add(f.reference_fidelity->rendered.psnr_db);
    reference_fidelity_foreground_psnr_db.add(f.reference_fidelity->rendered.foreground_psnr_db);
    reference_surface_mean_mm.add(1e3 * f.reference_fidelity->distance.mean_m);
    reference_surface_p95_mm.add(1e3 * f.reference_fidelity->distance.p95_m);
  }
}

}  // namespace ti::metrics
