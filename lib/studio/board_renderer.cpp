#include "board_renderer.h"

#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "core/error.h"
#include "studio.h"

namespace ti::studio {

void render_board_capture(
    const core::Rig& rig, const BoardCaptureOptions& o,
    const std::function<void(int, core::CameraRole, int, const cv::Mat&)>& sink) {
  o.board.validate();
  if (o.frames < 1 || !(o.frame_rate > 0))
    throw core::Error("board capture: need at least one frame and a positive frame rate");
  const int threads = std::max(1, std::min<int>(o.threads, int(rig.clusters.size())));
  std::exception_ptr failure;
  std::mutex failure_mutex;
  std::atomic<bool> stop = false;
  const auto work = [&](int worker) {
    try {
      // This worker's clusters, each with its own studio (the renderers keep scratch buffers).
      std::vector<std::unique_ptr<Studio>> studios;
      for (std::size_t i = std::size_t(worker); i < rig.clusters.size();
           i += std::size_t(threads)) {
        StudioSettings s;
        s.cluster = rig.clusters[i].id;
        s.seed = o.seed;
        studios.push_back(std::make_unique<Studio>(s, rig));
      }
      for (int f = 0; f < o.frames && !stop; ++f) {
        const double t = f / o.frame_rate;
        for (const auto& studio : studios) {
          const StudioFrame frame =
              studio->render_board(t, std::uint64_t(f) + 1, o.board, o.motion);
          const int id = studio->cluster().id;
          for (int ri = 0; ri < 3; ++ri)
            sink(id, core::kCameraRoles[ri], f, frame.images.gray[ri]);
          sink(id, core::CameraRole::kColour, f, frame.images.colour);
        }
      }
    } catch (...) {
      std::lock_guard lock(failure_mutex);
      if (!failure)
        failure = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w)
    pool.emplace_back(work, w);
  work(0);
  for (std::thread& t : pool)
    t.join();
  if (failure)
    std::rethrow_exception(failure);
}

}  // namespace ti::studio
