// The fused titrinocular clouds of a whole studio clip, frame i at i / fps seconds, computed once
// per clip (stereo on 12 clusters is most of a tracking benchmark's time) and optionally kept in
// a cache directory as PLY files, so that later runs of a benchmark read them instead. A cache
// holds what the studio and titrinocular gave when it was written: delete it when either
// changes.
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/studio_views.h"
#include "common/tracking_sources.h"
#include "core/error.h"
#include "io/ply.h"

namespace ti::test {

// The reference cameras of the studio rig's clusters (what tifuse puts in its caps as `views`).
inline std::vector<core::Camera> rig_views(const core::Rig& rig) {
  std::vector<core::Camera> v;
  for (const core::Cluster& c : rig.clusters)
    v.push_back(c.camera(core::CameraRole::kReference));
  return v;
}

// `frames` fused titrinocular clouds of the clip of `settings` at `fps`; with a cache directory,
// frame i is `<cache>/<label>-<i>.ply` (read when it exists, written when not).
inline std::vector<core::PointCloud> stereo_clip(const studio::StudioSettings& settings,
                                                 const std::string& label, int frames, double fps,
                                                 const std::filesystem::path& cache) {
  std::vector<core::PointCloud> out(static_cast<std::size_t>(frames));
  auto path = [&](int i) { return cache / (label + "-" + std::to_string(i) + ".ply"); };
  bool all = !cache.empty();
  for (int i = 0; all && i < frames; ++i)
    all = std::filesystem::exists(path(i));
  if (all) {
    for (int i = 0; i < frames; ++i) {
      std::ifstream in(path(i), std::ios::binary);
      const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), {}};
      io::PlyReadResult r = io::read_ply(bytes, true);
      if (r.status != io::PlyStatus::kComplete)
        throw core::Error(path(i).string() + ": " + r.error + " (delete the cache)");
      out[std::size_t(i)] = std::move(r.cloud);
    }
    return out;
  }
  StudioViews views(settings);
  const FrameSource source = fused_stereo_source(views);
  if (!cache.empty())
    std::filesystem::create_directories(cache);
  for (int i = 0; i < frames; ++i) {
    out[std::size_t(i)] = source(i, i / fps).cloud;
    if (!cache.empty()) {
      const std::vector<std::uint8_t> bytes = io::write_ply(out[std::size_t(i)]);
      std::ofstream(path(i), std::ios::binary)
          .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    if (i % 20 == 19) {
      std::fprintf(stderr, "  %s: stereo of frame %d of %d\n", label.c_str(), i + 1, frames);
    }
  }
  return out;
}

}  // namespace ti::test
