// Ground-truth depth of all 12 studio clusters at one time, and the true surface, for the
// fusion tests and benchmarks.
#pragma once

#include <memory>
#include <vector>

#include "core/rgbd_frame.h"
#include "core/rig.h"
#include "fusion/back_projection.h"
#include "fusion/fusion.h"
#include "metrics/surface_distance.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"
#include "true_surface.h"

namespace ti::test {

struct StudioViews {
  core::Rig rig = studio::make_studio_rig();
  std::vector<std::unique_ptr<studio::Studio>> studios;
  std::vector<std::unique_ptr<fusion::BackProjection>> projections;

  explicit StudioViews(const studio::StudioSettings& base = {}) {
    for (const core::Cluster& c : rig.clusters) {
      studio::StudioSettings s = base;
      s.cluster = c.id;
      studios.push_back(std::make_unique<studio::Studio>(s, rig));
      projections.push_back(
          std::make_unique<fusion::BackProjection>(c.camera(core::CameraRole::kReference)));
    }
  }

  // True depth + colour of every cluster at t, and the posed body.
  struct Frame {
    std::vector<core::RgbdFrame> truth;
    studio::PosedBody posed;
  };
  Frame truth(double t_s, std::uint64_t key) {
    Frame f;
    for (auto& s : studios) {
      studio::StudioFrame sf = s->render(t_s, key, studio::StudioOutput::kRgbd);
      f.truth.push_back(sf.truth);
      f.posed = std::move(sf.posed);
    }
    return f;
  }

  std::vector<fusion::ClusterView> views(const std::vector<core::RgbdFrame>& frames) const {
    std::vector<fusion::ClusterView> v;
    for (std::size_t i = 0; i < frames.size(); ++i)
      v.push_back({projections[i].get(), &frames[i], std::uint8_t(rig.clusters[i].id)});
    return v;
  }

  metrics::SurfaceDistance surface(const studio::PosedBody& posed) const {
    return metrics::SurfaceDistance(posed.positions, studios[0]->performer().body().triangles);
  }

  // The true person at `posed` for fidelity (metrics/fidelity.h): `points` samples of the surface
  // with the studio's lit colours (what a perfect camera would record), and the mesh.
  metrics::TrueSurface true_surface(const studio::PosedBody& posed,
                                    std::size_t points = 400000) const {
    return test::true_surface(studios[0]->performer().body(), posed, points);
  }
};

}  // namespace ti::test
