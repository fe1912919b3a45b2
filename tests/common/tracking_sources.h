// Clouds of a studio performance for the tracking tests and benchmark: body samples (cheap, for
// long runs), the 12 clusters' true depth fused with tifuse's settings, or their titrinocular
// depth fused the same way.
#pragma once

#include <memory>
#include <vector>

#include "common/studio_fusion.h"
#include "common/studio_stereo.h"
#include "common/studio_views.h"
#include "common/tracking_run.h"
#include "fusion/fusion.h"
#include "studio/performer_skeleton.h"
#include "studio/studio.h"
#include "studio/surface_samples.h"
#include "studio/tai_chi.h"

namespace ti::test {

// `points` samples of the posed body per frame (seed = frame).
inline FrameSource body_source(const studio::Performer& performer, std::size_t points) {
  return [&performer, points](int frame, double t) {
    TrackingFrame f;
    f.truth = performer.pose(t);
    f.cloud =
        studio::sample_surface(performer.body(), f.truth, points, 1000 + std::uint64_t(frame));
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
  auto fuser = std::make_shared<fusion::Fuser>(studio_fusion_settings());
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
    explicit State(StudioViews& v) : stereo(v) {}
    StudioStereo stereo;
    fusion::Fuser fuser{studio_fusion_settings()};
  };
  auto st = std::make_shared<State>(views);
  return [&views, st](int, double t) {
    TrackingFrame f;
    const std::vector<core::RgbdFrame> frames = st->stereo.frames(t, &f.truth);
    st->fuser.fuse(views.views(frames), f.cloud);
    return f;
  };
}

}  // namespace ti::test
