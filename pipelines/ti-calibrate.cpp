// ti-calibrate: calibrates a rig from a chessboard capture and writes its rig file
// (docs/calibration.md, docs/rig-file.md).
//
// The capture is a folder of images (--images DIR: cluster-<id>-<role>-<frame>.png, as
// pipelines/board-capture.sh writes from the studio or a real rig's capture program writes), or
// is rendered here by the studio (--studio: the board carried through the virtual rig). In the
// first --floor-frames frames the board stands on the floor (its bottom edge touching it) at
// three places or more: that gives the floor (y = 0, y up). The origin is on the floor below the
// middle of the rig, +z towards its first cluster.
//
// It prints each camera's lens from its own views, the bundle adjustment's progress, each
// camera's reprojection error, and how far the result is from the true rig (--studio) or from
// --truth RIG (an earlier calibration, or the rig a simulation was rendered with).
//
// Usage: ti-calibrate (--images DIR | --studio) --out RIG.yaml [--board 9x6@0.08+0.04]
//                     [--floor-frames 20] [--truth RIG.yaml]
//                     [--frames N] [--width W] [--clusters C] [--seed S] [--save-images DIR]
//                     [--threads T]
// --frames, --width, --clusters (a studio rig of C clusters evenly around the room), --seed and
// --save-images (write the rendered capture as a folder) are for --studio.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "calibration/board_capture.h"
#include "calibration/rig_calibration.h"
#include "calibration/rig_comparison.h"
#include "core/cpu_time.h"
#include "core/error.h"
#include "io/rig_file.h"
#include "studio/board_renderer.h"
#include "studio/studio_rig.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string images, out, truth, save_images;
  bool studio = false;
  std::string board = "9x6@0.08+0.04";
  int floor_frames = 20;
  int frames = 620;
  int width = 320;
  int clusters = 12;
  unsigned long long seed = 0;
  int threads = 2;
};

void usage() {
  std::fprintf(
      stderr,
      "usage: ti-calibrate (--images DIR | --studio) --out RIG.yaml [--board 9x6@0.08+0.04]\n"
      "                    [--floor-frames 20] [--truth RIG.yaml]\n"
      "                    [--frames N] [--width W] [--clusters C] [--seed S]\n"
      "                    [--save-images DIR] [--threads T]\n");
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    const auto take = [&]() {
      ++i;
      return std::string(v);
    };
    if (a == "--studio") {
      o.studio = true;
    } else if (!v) {
      std::fprintf(stderr, "ti-calibrate: %s needs a value\n", a.c_str());
      return false;
    } else if (a == "--images") {
      o.images = take();
    } else if (a == "--out") {
      o.out = take();
    } else if (a == "--truth") {
      o.truth = take();
    } else if (a == "--save-images") {
      o.save_images = take();
    } else if (a == "--board") {
      o.board = take();
    } else if (a == "--floor-frames") {
      o.floor_frames = std::atoi(take().c_str());
    } else if (a == "--frames") {
      o.frames = std::atoi(take().c_str());
    } else if (a == "--width") {
      o.width = std::atoi(take().c_str());
    } else if (a == "--clusters") {
      o.clusters = std::atoi(take().c_str());
    } else if (a == "--seed") {
      o.seed = std::strtoull(take().c_str(), nullptr, 10);
    } else if (a == "--threads") {
      o.threads = std::atoi(take().c_str());
    } else {
      std::fprintf(stderr, "ti-calibrate: unknown option %s\n", a.c_str());
      return false;
    }
  }
  if (o.studio == !o.images.empty()) {
    std::fprintf(stderr, "ti-calibrate: give either --images DIR or --studio\n");
    return false;
  }
  if (o.out.empty()) {
    std::fprintf(stderr, "ti-calibrate: --out RIG.yaml is required\n");
    return false;
  }
  if (o.floor_frames < 1 || o.frames < 1 || o.threads < 1 || o.width < 64 || o.width % 4 ||
      o.clusters < 2 || o.clusters > 255) {
    std::fprintf(stderr,
                 "ti-calibrate: need --floor-frames >= 1, --frames >= 1, --threads >= 1, "
                 "--width a multiple of 4 from 64, --clusters 2..255\n");
    return false;
  }
  return true;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The folder's images, read and searched for the board on `threads` threads.
void collect_folder(const Options& o, ti::calibration::ViewCollector& collector) {
  const auto images = ti::calibration::list_capture(o.images);
  std::printf("%s: %zu images\n", o.images.c_str(), images.size());
  std::atomic<std::size_t> next = 0;
  std::mutex failure_mutex;
  std::string failure;
  const auto work = [&] {
    for (std::size_t i; (i = next++) < images.size();) {
      try {
        const auto& img = images[i];
        const bool colour = img.role == ti::core::CameraRole::kColour;
        cv::Mat m = cv::imread(img.path.string(), colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
        if (m.empty())
          throw ti::core::Error(img.path.string() + ": not a readable PNG image");
        if (colour)
          cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
        collector.add(img.cluster, img.role, img.frame, m);
      } catch (const std::exception& e) {
        std::lock_guard lock(failure_mutex);
        if (failure.empty())
          failure = e.what();
        next = images.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < o.threads; ++t)
    pool.emplace_back(work);
  work();
  for (auto& t : pool)
    t.join();
  if (!failure.empty())
    throw ti::core::Error(failure);
}

ti::core::Rig studio_rig(const Options& o) {
  return ti::studio::make_studio_rig(
      {.width = o.width, .height = o.width * 3 / 4, .clusters = o.clusters});
}

void collect_studio(const Options& o, const ti::core::ChessBoard& board,
                    ti::calibration::ViewCollector& collector) {
  const ti::core::Rig rig = studio_rig(o);
  ti::studio::BoardCaptureOptions capture;
  capture.board = board;
  capture.frames = o.frames;
  capture.seed = o.seed;
  capture.threads = o.threads;
  capture.motion.floor_s = o.floor_frames / capture.frame_rate;
  if (!o.save_images.empty())
    fs::create_directories(o.save_images);
  std::printf("rendering the studio's board capture: %d frames of %zu clusters at %dx%d\n",
              o.frames, rig.clusters.size(), o.width, o.width * 3 / 4);
  std::atomic<long> done = 0, detect_us = 0;
  const long total = long(o.frames) * long(rig.clusters.size()) * 4;
  ti::studio::render_board_capture(
      rig, capture, [&](int cluster, ti::core::CameraRole role, int frame, const cv::Mat& image) {
        if (!o.save_images.empty()) {
          cv::Mat bgr = image;
          if (image.channels() == 3)
            cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
          const fs::path path =
              fs::path(o.save_images) / ti::calibration::capture_file_name(cluster, role, frame);
          if (!cv::imwrite(path.string(), bgr))
            throw ti::core::Error(path.string() + ": cannot write");
        }
        const double c0 = ti::core::thread_cpu_ms();
        collector.add(cluster, role, frame, image);
        detect_us += long(1000 * (ti::core::thread_cpu_ms() - c0));
        const long n = ++done;
        if (n % (total / 10 > 0 ? total / 10 : 1) == 0)
          std::printf("  %3ld %% of the images\n", 100 * n / total), std::fflush(stdout);
      });
  std::printf("board search: %.1f s of CPU time\n", detect_us * 1e-6);
}

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const ti::core::ChessBoard board = ti::core::parse_chess_board(o.board);
  ti::calibration::ViewCollector collector(board);
  if (o.studio)
    collect_studio(o, board, collector);
  else
    collect_folder(o, collector);
  const auto views = collector.views();
  long found = 0;
  for (const auto& c : views)
    found += long(c.views.size());
  std::printf(
      "board %s found in %ld of %ld images (%.1f s); views per camera "
      "(reference second third colour):\n",
      board.to_string().c_str(), found, collector.images(), seconds_since(t0));
  for (std::size_t i = 0; i < views.size(); ++i)
    std::printf("%s%s%4zu%s", views[i].role == ti::core::CameraRole::kReference ? "  cluster " : "",
                views[i].role == ti::core::CameraRole::kReference
                    ? (std::to_string(views[i].cluster) + ":").c_str()
                    : "",
                views[i].views.size(), views[i].role == ti::core::CameraRole::kColour ? "\n" : "");

  ti::calibration::CalibrationOptions co;
  co.board = board;
  for (int f = 0; f < o.floor_frames; ++f)
    co.floor_frames.insert(f);
  const auto result = ti::calibration::calibrate_rig(views, co, [](const std::string& line) {
    std::printf("%s\n", line.c_str()), std::fflush(stdout);
  });
  ti::io::save_rig(result.rig, o.out);

  std::printf("\n%-20s %6s %6s %8s %9s %9s\n", "camera", "views", "floor", "dropped", "rms px",
              "max px");
  double worst = 0;
  for (const auto& r : result.cameras) {
    std::printf("%-20s %6d %6d %8d %9.3f %9.3f\n",
                ti::calibration::camera_name(r.cluster, r.role).c_str(), r.views, r.floor_views,
                r.rejected, r.rms_px, r.max_px);
    worst = std::max(worst, r.rms_px);
  }
  std::printf("reprojection error: %.3f px over all corners, worst camera %.3f px\n", result.rms_px,
              worst);
  std::printf("wrote %s (%zu clusters) in %.1f s\n", o.out.c_str(), result.rig.clusters.size(),
              seconds_since(t0));

  if (o.studio || !o.truth.empty()) {
    const ti::core::Rig truth = o.truth.empty() ? studio_rig(o) : ti::io::load_rig(o.truth);
    const auto d = ti::calibration::compare_rigs(result.rig, truth);
    std::printf("\nagainst %s:\n%-20s %10s %9s %10s %9s %8s %8s\n",
                o.truth.empty() ? "the studio's true rig" : o.truth.c_str(), "camera", "centre mm",
                "angle deg", "aligned mm", "aligned deg", "focal %", "pp px");
    for (const auto& c : d.cameras)
      std::printf("%-20s %10.2f %9.3f %10.2f %11.3f %8.3f %8.2f\n",
                  ti::calibration::camera_name(c.cluster, c.role).c_str(), c.centre_mm, c.angle_deg,
                  c.aligned_centre_mm, c.aligned_angle_deg, c.focal_percent, c.principal_px);
    std::printf(
        "max: centre %.2f mm, angle %.3f deg; after alignment %.2f mm, %.3f deg "
        "(median %.2f mm, %.3f deg); focal %.3f %%, principal point %.2f px\n",
        d.max_centre_mm, d.max_angle_deg, d.max_aligned_centre_mm, d.max_aligned_angle_deg,
        d.median_aligned_centre_mm, d.median_aligned_angle_deg, d.max_focal_percent,
        d.max_principal_px);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    usage();
    return 2;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ti-calibrate: %s\n", e.what());
    return 1;
  }
}
