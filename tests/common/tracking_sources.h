// Clouds of a studio performance for the tracking tests and benchmark: body samples (cheap, for
// long runs), the 12 clusters' true depth fused with tifuse's settings, or their titrinocular
// depth fused the same way.
#pragma once

#include <memory>
#include <vector>

#include "common/body_cloud.h"
#include "common/studio_views.h"
#include "common/tracking_run.h"
#include "fusion/fusion.h"
#include "stereo/trinocular.h"
#include "studio/performer_skeleton.h"
#include "studio/studio.h"
#include "studio/tai_chi.h"

namespace ti::test {

// The fusion settings of tifuse's defaults.
inline fusion::FusionSettings tracking_fusion_settings() {
  fusion::FusionSettings s;
  s.voxel_m = 0.004;
  s.crop = fusion::CropBox{{-1, 0, -1}, {1, 2.5f, 1}};
  return s;
}

// `points` samples of the posed body per frame (seed = frame).
inline FrameSource body_source(const studio::Performer& performer, std::size_t points) {
  return [&performer, points](int frame, double t) {
    TrackingFrame f;
    f.truth = performer.pose(t);
    f.cloud = sample_body(f.truth, performer.body(), points, 1000 + std::uint64_t(frame));
    return f;
  };
}

// The performer of `settings` (the tai-chi form or a BVH file, on the procedural or a MakeHuman
// body), shared by the sources.
inline std::shared_ptr<studio::Performer> make_performer(const studio::StudioSettings& settings) {
  const studio::SharedBody body = studio::shared_body(settings.body);
  const studio::Performance performance = studio::make_performance(settings, *body.skeleton);
  return std::make_shared<studio::Performer>(*body.skeleton, body.body, performance.motion);
}

// True depth of the 12 clusters, fused.
inline FrameSource fused_truth_source(StudioViews& views) {
  auto fuser = std::make_shared<fusion::Fuser>(tracking_fusion_settings());
  return [&views, fuser](int frame, double t) {
    StudioViews::Frame sf = views.truth(t, 1 + std::uint64_t(frame));
    TrackingFrame f;
    fuser->fuse(views.views(sf.truth), f.cloud);
    f.truth = std::move(sf.posed);
    return f;
  };
}

// titrinocular's depth of the 12 clusters (after learning the empty studio), fused.
inline FrameSource fused_stereo_source(StudioViews& views) {
  struct State {
    std::vector<stereo::TrinocularDepth> depth;
    fusion::Fuser fuser{tracking_fusion_settings()};
    std::uint64_t key = 1;
  };
  auto st = std::make_shared<State>();
  for (const core::Cluster& c : views.rig.clusters)
    st->depth.emplace_back(c);
  core::RgbdFrame scratch;
  for (int i = 0; i < st->depth[0].options().background.learn_frames; ++i, ++st->key)
    for (std::size_t c = 0; c < st->depth.size(); ++c) {
      const auto f = views.studios[c]->render_empty(i / 15.0, st->key);
      st->depth[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                           scratch);
    }
  return [&views, st](int, double t) {
    std::vector<core::RgbdFrame> frames(st->depth.size());
    TrackingFrame f;
    for (std::size_t c = 0; c < st->depth.size(); ++c) {
      auto sf = views.studios[c]->render(t, st->key, studio::StudioOutput::kCluster, false);
      st->depth[c].process({sf.images.gray[0], sf.images.gray[1], sf.images.gray[2]},
                           sf.images.colour, frames[c]);
      if (c == 0)
        f.truth = std::move(sf.posed);
    }
    ++st->key;
    st->fuser.fuse(views.views(frames), f.cloud);
    return f;
  };
}

}  // namespace ti::test
