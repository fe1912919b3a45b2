// The skeleton codec on studio sequences: size, ratio and quality at several residual levels,
// and the encoder's and decoder's speed. Run from the project root:
//   build/tests/bench_skel_codec [--input body|truth|stereo] [--motion FILE.bvh] [--frames N]
//       [--start S] [--levels 0,25,50,100] [--pose tracked|true] [--key-interval K]
// The sequence: N frames at 15 frames/s from S seconds of the studio's performance (the tai-chi
// form, or a BVH file's motion) on the procedural body, from body samples (75,000 per frame),
// the 12 clusters' true depth fused, or titrinocular's depth fused. The skeleton is the
// performer's; the tracker (lib/skeleton) starts from the true pose of the first frame and
// tracks the rest (--pose true codes the true poses instead, to separate the codec's loss from
// the tracker's). For every level the same frames go through tiskelenc's encoder and
// tiskeldec's decoder: a key frame first and every K frames (default: only the first).
//
// Printed per level: the key frame's bytes, delta frames' mean bytes and ratio (raw 15 bytes per
// input point / bytes), the stream's ratio with its key frames, rendered PSNR over six views
// (full image and foreground) and D1 PSNR of the decoded clouds against the input clouds (means
// over the delta frames), fidelity to the person (rendered PSNR against the true surface with its
// lit colours, full and foreground, and the decoded points' distance to it, mean and 95th
// percentile; metrics/fidelity.h; the input's own figure in the header), and CPU milliseconds
// per frame (medians): tracking, encoding, decoding.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "codec/rate_control.h"
#include "codec/skel_codec.h"
#include "common/shared_data.h"
#include "common/tracking_run.h"
#include "common/tracking_sources.h"
#include "common/true_surface.h"
#include "core/cpu_time.h"
#include "core/error.h"
#include "metrics/cloud_quality.h"
#include "metrics/frame_quality.h"
#include "skeleton/tracker.h"

namespace {

struct Options {
  std::string input = "truth";
  std::string motion;
  int frames = 30;
  double start_s = 2;
  std::vector<int> levels = {0, 25, 50, 100};
  std::vector<double> bitrates;  // kbit/s: rate-controlled streams instead of levels
  int quality_every = 5;         // of a rate-controlled stream, the frames measured
  bool true_pose = false;
  int key_interval = 0;
  ti::codec::SkelEncoderOptions encoder;
  ti::codec::SkelDecoderOptions decoder;
};

double median(std::vector<double> v) {
  if (v.empty())
    return 0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Poses {
  std::vector<ti::core::Pose> poses;
  std::vector<double> track_ms;
};

// Rate-controlled streams (codec/rate_control.h) over the frames, a key frame every
// --key-interval frames (150 when 0): every sliding window of a second against the target, and
// the quality of every --quality-every'th frame.
void run_bitrates(const Options& o, const ti::core::Skeleton& skeleton,
                  const std::vector<ti::test::TrackingFrame>& frames, const Poses& poses,
                  const std::vector<ti::metrics::TrueSurface>& truths) {
  const int interval = o.key_interval > 0 ? o.key_interval : 150;
  std::printf(
      "\n| target kbit/s | mean kbit/s | worst 1 s window | windows within 10 %% | 1 s blocks "
      "within 10 %% | key frames kB | mean level | PSNR dB | fidelity dB | fg fidelity dB | to the "
      "surface mm | encode ms |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const double kbps : o.bitrates) {
    ti::codec::RateControlOptions ro;
    ro.bitrate_kbps = kbps;
    ro.fps = 15;
    ti::codec::RateController rate(ro);
    ti::codec::SkelEncoder encoder(skeleton, o.encoder);
    ti::codec::SkelDecoder decoder(o.decoder);
    std::vector<std::uint8_t> bytes;
    ti::codec::SkelDecodedFrame decoded;
    ti::metrics::QualitySummary quality;
    std::vector<double> sizes, enc_ms;
    double key_bytes = 0, levels = 0;
    int keys = 0, deltas = 0;
    for (int i = 0; i < int(frames.size()); ++i) {
      const auto& f = frames[std::size_t(i)];
      ti::codec::SkelEncodeStats st;
      ti::codec::RateDecision d;
      ti::codec::encode_at_rate(encoder, rate, o.encoder, f.cloud, poses.poses[std::size_t(i)],
                                i % interval == 0, interval - i % interval, bytes, st, d);
      if (decoder.decode(bytes, decoded) != ti::codec::SkelDecodeStatus::kDecoded)
        throw ti::core::Error("the decoder refused frame " + std::to_string(i));
      sizes.push_back(double(bytes.size()));
      enc_ms.push_back(st.cpu_ms);
      if (st.key) {
        key_bytes += double(bytes.size());
        ++keys;
      } else {
        levels += st.residual_level;
        ++deltas;
      }
      if (i % o.quality_every == 0) {
        ti::metrics::FrameQuality q = ti::metrics::compare_frame(f.cloud, decoded.cloud, {});
        q.fidelity = ti::metrics::measure_fidelity_as_captured(truths[std::size_t(i)], f.cloud,
                                                               decoded.cloud);
        quality.add(q);
      }
      std::fprintf(stderr, "\r%.0f kbit/s: frame %d, %zu bytes, rung %d, window %.0f kbit/s   ",
                   kbps, i, bytes.size(), d.rung, d.window_kbps);
    }
    std::fprintf(stderr, "\n");
    // Sliding windows of 15 frames, and consecutive one-second blocks.
    const double target = kbps * 1000 / 8;
    double worst = 0, total = 0;
    int windows = 0, inside = 0, blocks = 0, blocks_inside = 0;
    for (std::size_t a = 0; a + 15 <= sizes.size(); ++a) {
      double sum = 0;
      for (std::size_t k = a; k < a + 15; ++k)
        sum += sizes[k];
      const double dev = sum / target - 1;
      if (std::abs(dev) > std::abs(worst))
        worst = dev;
      ++windows;
      inside += std::abs(dev) <= 0.1;
      if (a % 15 == 0) {
        ++blocks;
        blocks_inside += std::abs(dev) <= 0.1;
      }
    }
    for (const double b : sizes)
      total += b;
    std::printf(
        "| %.0f | %.1f | %+.1f %% | %d of %d | %d of %d | %.1f | %.1f | %.2f | %.2f | %.2f | %.1f "
        "/ "
        "%.1f | %.2f |\n",
        kbps, total * 8 / 1000 / (double(sizes.size()) / 15), 100 * worst, inside, windows,
        blocks_inside, blocks, keys ? key_bytes / keys / 1000 : 0, deltas ? levels / deltas : 0,
        quality.psnr_db.mean, quality.fidelity_psnr_db.mean,
        quality.fidelity_foreground_psnr_db.mean, quality.surface_mean_mm.mean,
        quality.surface_p95_mm.mean, median(enc_ms));
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool v = i + 1 < argc;
    if (a == "--input" && v)
      o.input = argv[++i];
    else if (a == "--motion" && v)
      o.motion = argv[++i];
    else if (a == "--frames" && v)
      o.frames = std::atoi(argv[++i]);
    else if (a == "--start" && v)
      o.start_s = std::atof(argv[++i]);
    else if (a == "--key-interval" && v)
      o.key_interval = std::atoi(argv[++i]);
    else if (a == "--jpeg-quality" && v)
      o.encoder.jpeg_quality = std::atoi(argv[++i]);
    else if (a == "--depth-step" && v)
      o.encoder.depth_step_mm = std::atof(argv[++i]);
    else if (a == "--pose-tolerance" && v)
      o.encoder.pose_tolerance_mm = std::atof(argv[++i]);
    else if (a == "--dead-zone" && v)
      o.encoder.dead_zone = std::atof(argv[++i]);
    else if (a == "--occupancy-level" && v)
      o.encoder.occupancy_level = std::atoi(argv[++i]);
    else if (a == "--grid-density" && v)
      o.encoder.grid_density = std::atof(argv[++i]);
    else if (a == "--model-step" && v)
      o.encoder.model_depth_step_mm = std::atof(argv[++i]);
    else if (a == "--model-radius-quality" && v)
      o.encoder.model_radius_quality = std::atoi(argv[++i]);
    else if (a == "--model-quality" && v)
      o.encoder.model_jpeg_quality = std::atoi(argv[++i]);
    else if (a == "--smoothing" && v)
      o.encoder.smoothing = std::atoi(argv[++i]);
    else if (a == "--noise-threshold" && v)
      o.encoder.noise_threshold_mm = std::atof(argv[++i]);
    else if (a == "--noisy-step" && v)
      o.encoder.noisy_step = std::atof(argv[++i]);
    else if (a == "--memory" && v)
      o.encoder.residual_memory = std::atof(argv[++i]);
    else if (a == "--model-closing" && v)
      o.encoder.model_closing = std::atoi(argv[++i]);
    else if (a == "--blend-limit" && v)
      o.decoder.blend_limit_m = std::atof(argv[++i]) * 1e-3;
    else if (a == "--upsample" && v)
      o.decoder.upsample = std::atoi(argv[++i]);
    else if (a == "--pose" && v) {
      const std::string_view p = argv[++i];
      o.true_pose = p == "true";
    } else if (a == "--bitrate" && v) {
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ','))
        o.bitrates.push_back(std::atof(item.c_str()));
    } else if (a == "--quality-every" && v) {
      o.quality_every = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--levels" && v) {
      o.levels.clear();
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ','))
        o.levels.push_back(std::atoi(item.c_str()));
    } else {
      std::fprintf(
          stderr,
          "usage: bench_skel_codec [--input body|truth|stereo] [--motion FILE.bvh] "
          "[--frames N] [--start S] [--levels 0,25,50,100] [--bitrate KBPS,...] "
          "[--quality-every N] [--pose tracked|true] "
          "[--key-interval K] [--jpeg-quality Q] [--depth-step MM] [--pose-tolerance MM] "
          "[--dead-zone STEPS] "
          "[--occupancy-level L] [--grid-density CELLS] [--model-step MM] "
          "[--model-radius-quality Q] [--model-quality Q] [--model-closing N] [--smoothing CELLS] "
          "[--noise-threshold MM] [--noisy-step F] [--memory POINTS] "
          "[--upsample N] [--blend-limit MM]\n");
      return 2;
    }
  }
  if (o.frames < 2 || (o.input != "body" && o.input != "truth" && o.input != "stereo")) {
    std::fprintf(stderr, "bench_skel_codec: --input is body, truth or stereo; --frames >= 2\n");
    return 2;
  }
  try {
    ti::studio::StudioSettings settings;
    settings.motion_path = o.motion;
    auto performer = ti::test::make_performer(settings);
    std::optional<ti::test::StudioViews> views;
    ti::test::FrameSource source;
    if (o.input == "body") {
      source = ti::test::body_source(*performer, 75000);
    } else {
      views.emplace(settings);
      source = o.input == "truth" ? ti::test::fused_truth_source(*views)
                                  : ti::test::fused_stereo_source(*views);
    }
    std::vector<ti::test::TrackingFrame> frames;
    for (int i = 0; i < o.frames; ++i) {
      frames.push_back(source(i, o.start_s + i / 15.0));
      std::fprintf(stderr, "\rframe %d of %d: %zu points", i + 1, o.frames,
                   frames.back().cloud.size());
    }
    std::fprintf(stderr, "\n");
    // The true person of every frame, and what the input itself gives against it.
    std::vector<ti::metrics::TrueSurface> truths;
    ti::metrics::QualitySummary input_fidelity;
    for (const ti::test::TrackingFrame& f : frames) {
      truths.push_back(ti::test::true_surface(performer->body(), f.truth));
      ti::metrics::FrameQuality q;
      q.fidelity = ti::metrics::measure_fidelity_as_captured(truths.back(), f.cloud, f.cloud);
      input_fidelity.add(q);
    }
    // Poses: tracked once, shared by every level.
    Poses poses;
    ti::skeleton::ArticulatedTracker tracker(performer->skeleton());
    double joint_error = 0;
    for (int i = 0; i < o.frames; ++i) {
      const double t = o.start_s + i / 15.0;
      if (i == 0 || o.true_pose) {
        if (i == 0)
          tracker.initialise(frames[0].cloud, frames[0].truth.pose, t);
        poses.poses.push_back(frames[std::size_t(i)].truth.pose);
        continue;
      }
      const ti::skeleton::TrackResult r = tracker.track(frames[std::size_t(i)].cloud, t);
      poses.poses.push_back(r.pose);
      poses.track_ms.push_back(r.stats.total_ms);
      joint_error += ti::test::joint_error_m(r.joint_positions_m,
                                             frames[std::size_t(i)].truth.joint_positions_m) /
                     (o.frames - 1);
    }
    std::printf("# skeleton codec: %s, %s, %d frames from %.2f s, poses %s", o.input.c_str(),
                o.motion.empty() ? "tai-chi form" : o.motion.c_str(), o.frames, o.start_s,
                o.true_pose ? "true" : "tracked");
    if (!o.true_pose)
      std::printf(" (mean joint error %.2f mm, tracking %.2f ms)", joint_error * 1e3,
                  median(poses.track_ms));
    std::printf("; the input against the person: %.2f dB (foreground %.2f), %.1f / %.1f mm",
                input_fidelity.fidelity_psnr_db.mean,
                input_fidelity.fidelity_foreground_psnr_db.mean,
                input_fidelity.surface_mean_mm.mean, input_fidelity.surface_p95_mm.mean);
    if (!o.bitrates.empty()) {
      run_bitrates(o, tracker.skeleton(), frames, poses, truths);
      return 0;
    }
    std::printf(
        "\n| level | key bytes | delta bytes | delta ratio | stream ratio | PSNR dB | "
        "fg PSNR dB | D1 dB | fidelity dB | fg fidelity dB | to the surface mm | points out/in "
        "| encode ms | decode ms |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const int level : o.levels) {
      ti::codec::SkelEncoderOptions eo = o.encoder;
      eo.residual_level = level;
      ti::codec::SkelEncoder encoder(tracker.skeleton(), eo);
      ti::codec::SkelDecoder decoder(o.decoder);
      std::vector<std::uint8_t> bytes;
      ti::codec::SkelDecodedFrame decoded;
      ti::metrics::QualitySummary quality;
      double key_bytes = 0, delta_bytes = 0, all_bytes = 0, raw = 0, raw_delta = 0, out_points = 0,
             in_points = 0;
      int deltas = 0;
      double occ = 0, dep = 0, col = 0, pose_b = 0, decoded_joint_error = 0;
      ti::metrics::QualitySummary key_quality;
      std::vector<double> enc_ms, dec_ms;
      for (int i = 0; i < o.frames; ++i) {
        const auto& f = frames[std::size_t(i)];
        const bool key = o.key_interval > 0 && i % o.key_interval == 0;
        ti::codec::SkelEncodeStats st;
        encoder.encode(f.cloud, poses.poses[std::size_t(i)], key, bytes, &st);
        const double t0 = ti::core::thread_cpu_ms();
        if (decoder.decode(bytes, decoded) != ti::codec::SkelDecodeStatus::kDecoded)
          throw ti::core::Error("the decoder refused frame " + std::to_string(i));
        dec_ms.push_back(ti::core::thread_cpu_ms() - t0);
        enc_ms.push_back(st.cpu_ms);
        const double r = double(ti::codec::raw_cloud_bytes(f.cloud.size()));
        raw += r;
        all_bytes += double(bytes.size());
        if (st.key) {
          key_bytes = double(bytes.size());
          key_quality.add(ti::metrics::compare_frame(f.cloud, decoded.cloud, {}));
          const ti::metrics::CloudQuality q = ti::metrics::cloud_quality(f.cloud, decoded.cloud);
          std::fprintf(
              stderr,
              "key frame %d: %zu points of %zu; reference to decoded mean %.2f, p95 "
              "%.2f, max %.1f mm; decoded to reference mean %.2f, p95 %.2f mm; RGB "
              "PSNR %.1f dB; %zu bytes: skeleton and pose %zu, radius %zu, colour %zu, %zu "
              "cells, noise %.2f mm\n",
              i, decoded.cloud.size(), f.cloud.size(), 1e3 * q.reference_to_test.mean_distance_m,
              1e3 * q.reference_to_test.p95_distance_m, 1e3 * q.reference_to_test.max_distance_m,
              1e3 * q.test_to_reference.mean_distance_m, 1e3 * q.test_to_reference.p95_distance_m,
              q.rgb_psnr_db, bytes.size(), bytes.size() - st.depth_bytes - st.colour_bytes,
              st.depth_bytes, st.colour_bytes, st.model_cells, st.model_noise_mm);
          continue;
        }
        decoded_joint_error += ti::test::joint_error_m(
            ti::core::joint_positions(*decoded.skeleton, decoded.link_transforms),
            f.truth.joint_positions_m);
        occ += double(st.occupancy_bytes);
        dep += double(st.depth_bytes);
        col += double(st.colour_bytes);
        pose_b += double(st.pose_bytes);
        ++deltas;
        raw_delta += r;
        delta_bytes += double(bytes.size());
        out_points += double(decoded.cloud.size());
        in_points += double(f.cloud.size());
        ti::metrics::FrameQuality q = ti::metrics::compare_frame(f.cloud, decoded.cloud, {});
        q.fidelity = ti::metrics::measure_fidelity_as_captured(truths[std::size_t(i)], f.cloud,
                                                               decoded.cloud);
        quality.add(q);
      }
      std::printf(
          "| %d | %.0f | %.0f | %.1f | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %.1f / %.1f | "
          "%.2f | %.2f | %.2f |\n",
          level, key_bytes, deltas ? delta_bytes / deltas : 0,
          delta_bytes > 0 ? raw_delta / delta_bytes : 0, raw / all_bytes, quality.psnr_db.mean,
          quality.foreground_psnr_db.mean, quality.d1_psnr_db.mean, quality.fidelity_psnr_db.mean,
          quality.fidelity_foreground_psnr_db.mean, quality.surface_mean_mm.mean,
          quality.surface_p95_mm.mean, in_points > 0 ? out_points / in_points : 0, median(enc_ms),
          median(dec_ms));
      if (deltas)
        std::fprintf(stderr,
                     "level %d: delta frames' pose %.1f, occupancy %.0f, depth %.0f, colour %.0f "
                     "bytes; key frames %.2f dB; decoded joints %.2f mm from the true ones\n",
                     level, pose_b / deltas, occ / deltas, dep / deltas, col / deltas,
                     key_quality.psnr_db.mean, 1e3 * decoded_joint_error / deltas);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_skel_codec: %s\n", e.what());
    return 1;
  }
  return 0;
}
