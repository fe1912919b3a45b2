// titrinocular on every cluster of the studio, its background learnt from the empty studio
// first, as the cluster computers of a session do: the measured depth the tracking tests and the
// benchmarks fuse.
#pragma once

#include <cstdint>
#include <vector>

#include "common/studio_views.h"
#include "core/rgbd_frame.h"
#include "stereo/trinocular.h"

namespace ti::test {

class StudioStereo {
 public:
  explicit StudioStereo(StudioViews& views) : views_(views) {
    for (const core::Cluster& c : views.rig.clusters)
      depth_.emplace_back(c);
    core::RgbdFrame scratch;
    for (int i = 0; i < depth_[0].options().background.learn_frames; ++i, ++key_)
      for (std::size_t c = 0; c < depth_.size(); ++c) {
        const auto f = views.studios[c]->render_empty(i / 15.0, key_);
        depth_[c].process({f.images.gray[0], f.images.gray[1], f.images.gray[2]}, f.images.colour,
                          scratch);
      }
  }

  // Every cluster's depth and registered colour at time t; the true posed body in `posed`.
  std::vector<core::RgbdFrame> frames(double t, studio::PosedBody* posed = nullptr) {
    std::vector<core::RgbdFrame> out(depth_.size());
    for (std::size_t c = 0; c < depth_.size(); ++c) {
      auto sf = views_.studios[c]->render(t, key_, studio::StudioOutput::kCluster, false);
      depth_[c].process({sf.images.gray[0], sf.images.gray[1], sf.images.gray[2]}, sf.images.colour,
                        out[c]);
      if (c == 0 && posed)
        *posed = std::move(sf.posed);
    }
    ++key_;
    return out;
  }

 private:
  StudioViews& views_;
  std::vector<stereo::TrinocularDepth> depth_;
  std::uint64_t key_ = 1;
};

}  // namespace ti::test
