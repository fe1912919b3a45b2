// One frame's quality figures (rendered PSNR, D1 and colour PSNR, neighbour distances) and their
// summary over a sequence: what ticompare posts, and what the codec benchmark tabulates.
//
// Thread-safety: compare_frame() is a pure function; a QualitySummary is a plain value.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>

#include "cloud_quality.h"
#include "core/point_cloud.h"
#include "fidelity.h"
#include "rendered_quality.h"

namespace ti::metrics {

struct CompareOptions {
  bool rendered = true;  // the six-view rendered PSNR
  bool geometry = true;  // D1, colour PSNR and neighbour distances
  render::RenderSettings render;
  render::ViewCamera camera;
  double peak_m = 0;  // D1 peak; 0: the reference's largest bounding-box edge
};

struct FrameQuality {
  std::size_t reference_points = 0, test_points = 0;
  std::optional<RenderedQuality> rendered;
  // Left out when either cloud has no finite point (nothing to match).
  std::optional<CloudQuality> geometry;
  // Fidelity to the person (fidelity.h) of the test cloud and of the reference itself: filled by
  // the caller where the true surface is known (compare_frame leaves them out).
  std::optional<Fidelity> fidelity, reference_fidelity;
};

// Throws core::Error for invalid render settings or camera, or a bad peak.
FrameQuality compare_frame(const core::PointCloud& reference, const core::PointCloud& test,
                           const CompareOptions& options = {});

// Running figures over frames. A PSNR is averaged in dB over the frames where it is finite;
// frames where it is infinite (identical) are counted apart.
class QualitySummary {
 public:
  struct Figure {
    std::size_t frames = 0;    // frames that had the figure
    std::size_t infinite = 0;  // of which identical (+infinity)
    double mean = 0;           // over the finite ones
    double min = std::numeric_limits<double>::infinity();
    void add(double value);
  };

  void add(const FrameQuality& frame);

  std::size_t frames = 0;
  Figure psnr_db, foreground_psnr_db, d1_psnr_db, luma_psnr_db, rgb_psnr_db;
  Figure mean_distance_mm, p95_distance_mm;  // test -> reference
  // Fidelity to the person: rendered PSNR against the true surface (full, foreground) and the
  // distance to it (mean, 95th percentile), of the test cloud and of the reference.
  Figure fidelity_psnr_db, fidelity_foreground_psnr_db, surface_mean_mm, surface_p95_mm;
  Figure reference_fidelity_psnr_db, reference_fidelity_foreground_psnr_db,
      reference_surface_mean_mm, reference_surface_p95_mm;
  double reference_points_mean = 0, test_points_mean = 0;
};

}  // namespace ti::metrics
