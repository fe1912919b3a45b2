// The codec benchmark: one studio sequence through every codec at several settings, one table.
// Run from the project root:
//   build/tests/bench_codecs [--input truth|stereo] [--motion FILE.bvh] [--body DIR] [--frames N]
//       [--start S] [--out DIR] [--only skeleton]
// It prints the table and writes it to DIR (default docs/benchmarks) as codecs-<input>.csv and
// codecs-<input>.md (codecs-<input>-<motion>.* with a BVH file), with a rate-distortion plot
// codecs-<input>.png (rendered PSNR against bits per point). docs/benchmarks.md explains the
// columns and quotes the table. With --bitrates KBPS,... it runs instead the skeleton codec
// holding each rate (codec/rate_control.h; the first frame the stream's key frame) and H.264 at
// the same rates (x264's CBR, 10-bit depth, the rate split 50/50, 30/70 and 15/85 between colour
// and depth), written as codecs-<input>-rate.*, with the fidelity plotted too
// (codecs-<input>-rate-fidelity.png).
//
// The sequence: N consecutive frames at 15 frames/s (default 10 from 2 s) of the studio's
// tai-chi form (or a BVH file's motion), the 12 clusters' true depth (truth; colour blacked out
// where there is no depth,
// as a cluster that subtracted the background sends it) or titrinocular's depth (stereo), fused
// with tifuse's defaults. That fused cloud is the reference every codec is measured against and the
// raw size: 15 bytes per point (3 x float32 + 3 x uint8). Each codec is the real library, run
// here frame after frame in order (codecs that predict from earlier frames do so):
// - raw: the fused cloud itself;
// - RLE + zlib: the original system's cluster link, every cluster's maps coded losslessly, fused
//   again after decoding (lib/codec/rgbd_rlez.h);
// - Draco (libdraco) at several position quantisations, colour 8-bit, speed 5;
// - PCL's octree compression, its low, medium and high resolution online profiles with colour;
// - H.264 (x264enc, avdec_h264) on the 12 clusters' colour and depth maps tiled into two
//   1280x720 videos, constant quantiser 18, 26, 34, 42, depth as 8- or 10-bit inverse depth
//   (baselines/h264_codec.cpp);
// - the project's skeleton codec at residual levels 0, 25, 50 and 100 % (skeleton_codec.cpp):
//   the tracker starts from the true pose of the frame before the sequence, which is the key
//   frame, so the measured frames are delta frames.
//
// Columns: bytes per frame, ratio (raw / compressed), bits per point (of the reference),
// Mbit/s at 15 frames/s, rendered PSNR over six views (full image and foreground, docs/metrics.md),
// D1 PSNR (peak: the reference's largest bounding-box edge), fidelity to the person (rendered PSNR,
// full and foreground, against the performer's true surface with its true lit colours, and the
// points' distance to the true surface, mean and 95th percentile: metrics/fidelity.h; the raw row
// is the captured cloud's own), encode and decode CPU ms per frame (mean; CPU time of all the
// process's threads, as x264 uses several). PSNRs are means over the frames; "inf" is lossless.
#include <gst/gst.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "baselines/cloud_codec.h"
#include "common/studio_fusion.h"
#include "common/studio_stereo.h"
#include "common/studio_views.h"
#include "core/cpu_time.h"
#include "metrics/fidelity.h"
#include "metrics/frame_quality.h"

namespace {

using ti::bench::BenchFrame;
using ti::bench::CloudCodec;

struct Options {
  std::string input = "truth";
  std::string motion;  // BVH file; empty: the tai-chi form
  std::string body;    // empty: the procedural body
  bool only_skeleton = false;
  std::vector<int> bitrates;  // kbit/s: the skeleton codec and H.264 at these rates instead
  int frames = 10;
  double start_s = 2;
  std::filesystem::path out = "docs/benchmarks";
};

// The frame before the sequence (the skeleton codec's key frame) first, then the sequence; and
// each frame's true person, for fidelity.
std::vector<BenchFrame> make_frames(ti::test::StudioViews& views, const Options& o,
                                    std::vector<ti::metrics::TrueSurface>& truths) {
  ti::fusion::Fuser fuser(ti::test::studio_fusion_settings());
  std::vector<BenchFrame> frames;
  std::optional<ti::test::StudioStereo> stereo;
  if (o.input == "stereo")
    stereo.emplace(views);
  std::uint64_t key = 1;
  for (int i = -1; i < o.frames; ++i, ++key) {
    const double t = o.start_s + i / 15.0;
    BenchFrame f;
    f.t_s = t;
    ti::studio::PosedBody posed;
    if (stereo) {
      f.clusters = stereo->frames(t, &posed);
      f.pose = posed.pose;
    } else {
      // A cluster sends its foreground only: the studio's ground truth has the room's colour
      // where there is no depth, which titrinocular (and a real cluster) leaves black.
      ti::test::StudioViews::Frame sf = views.truth(t, key);
      f.clusters = std::move(sf.truth);
      posed = std::move(sf.posed);
      f.pose = posed.pose;
      for (ti::core::RgbdFrame& c : f.clusters)
        c.colour.setTo(cv::Scalar::all(0), c.depth_mm == 0);
    }
    fuser.fuse(views.views(f.clusters), f.cloud);
    truths.push_back(views.true_surface(posed));
    frames.push_back(std::move(f));
    std::fprintf(stderr, "\rframe %d of %d: %zu points", i + 2, o.frames + 1,
                 frames.back().cloud.size());
  }
  std::fprintf(stderr, "\n");
  return frames;
}

struct Row {
  std::string codec, setting;
  double raw_bytes = 0, bytes = 0, points = 0;
  double encode_ms = 0, decode_ms = 0;
  ti::metrics::QualitySummary quality;  // fidelity to the person too
  double ratio() const { return raw_bytes / bytes; }
  double bits_per_point() const { return 8 * bytes / points; }
  double mbit_s() const { return 8 * bytes * 15 / 1e6; }
};

Row run_codec(CloudCodec& codec, const std::vector<BenchFrame>& frames,
              const std::vector<ti::metrics::TrueSurface>& truths) {
  Row r;
  r.codec = codec.name();
  r.setting = codec.setting();
  ti::metrics::CompareOptions q;
  const double n = double(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const BenchFrame& f = frames[i];
    // Process CPU time: x264 and avdec_h264 work in GStreamer's threads.
    const double t0 = ti::core::process_cpu_ms();
    const std::vector<std::uint8_t> bytes = codec.encode(f);
    const double t1 = ti::core::process_cpu_ms();
    const ti::core::PointCloud decoded = codec.decode(bytes);
    const double t2 = ti::core::process_cpu_ms();
    r.encode_ms += (t1 - t0) / n;
    r.decode_ms += (t2 - t1) / n;
    r.bytes += double(bytes.size()) / n;
    r.raw_bytes += 15.0 * double(f.cloud.size()) / n;
    r.points += double(f.cloud.size()) / n;
    ti::metrics::FrameQuality fq = ti::metrics::compare_frame(f.cloud, decoded, q);
    fq.fidelity = ti::metrics::measure_fidelity_as_captured(truths[i], f.cloud, decoded);
    r.quality.add(fq);
  }
  std::fprintf(stderr, "%s, %s: %.0f bytes, %.1f dB, %.1f dB against the person\n", r.codec.c_str(),
               r.setting.c_str(), r.bytes, r.quality.psnr_db.mean, r.quality.fidelity_psnr_db.mean);
  return r;
}

// A PSNR figure: the mean over finite frames, "inf" when every frame was identical.
std::string db(const ti::metrics::QualitySummary::Figure& f) {
  if (f.frames == 0)
    return "-";
  if (f.infinite == f.frames)
    return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", f.mean);
  return buf;
}

std::string num(double v, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void write_outputs(const std::vector<Row>& rows, const Options& o, const std::string& header) {
  std::ostringstream md, csv;
  md << header << "\n\n"
     << "| codec | setting | bytes/frame | ratio | bits/point | Mbit/s at 15 fps | rendered PSNR "
        "(dB) | foreground PSNR (dB) | D1 PSNR (dB) | fidelity PSNR (dB) | fidelity foreground "
        "PSNR (dB) | to the surface, mean / 95th (mm) | encode ms | decode ms |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "codec,setting,raw_bytes,bytes,ratio,bits_per_point,mbit_s,psnr_db,foreground_psnr_db,"
         "d1_psnr_db,fidelity_psnr_db,fidelity_foreground_psnr_db,surface_mean_mm,surface_p95_mm,"
         "encode_ms,decode_ms\n";
  for (const Row& r : rows) {
    md << "| " << r.codec << " | " << r.setting << " | " << num(r.bytes, "%.0f") << " | "
       << num(r.ratio(), "%.1f") << " | " << num(r.bits_per_point(), "%.2f") << " | "
       << num(r.mbit_s(), "%.2f") << " | " << db(r.quality.psnr_db) << " | "
       << db(r.quality.foreground_psnr_db) << " | " << db(r.quality.d1_psnr_db) << " | "
       << db(r.quality.fidelity_psnr_db) << " | " << db(r.quality.fidelity_foreground_psnr_db)
       << " | " << num(r.quality.surface_mean_mm.mean, "%.1f") << " / "
       << num(r.quality.surface_p95_mm.mean, "%.1f") << " | " << num(r.encode_ms, "%.1f") << " | "
       << num(r.decode_ms, "%.1f") << " |\n";
    csv << '"' << r.codec << "\",\"" << r.setting << "\"," << num(r.raw_bytes, "%.0f") << ","
        << num(r.bytes, "%.0f") << "," << num(r.ratio(), "%.3f") << ","
        << num(r.bits_per_point(), "%.4f") << "," << num(r.mbit_s(), "%.4f") << ","
        << db(r.quality.psnr_db) << "," << db(r.quality.foreground_psnr_db) << ","
        << db(r.quality.d1_psnr_db) << "," << db(r.quality.fidelity_psnr_db) << ","
        << db(r.quality.fidelity_foreground_psnr_db) << ","
        << num(r.quality.surface_mean_mm.mean, "%.2f") << ","
        << num(r.quality.surface_p95_mm.mean, "%.2f") << "," << num(r.encode_ms, "%.2f") << ","
        << num(r.decode_ms, "%.2f") << "\n";
  }
  std::printf("%s", md.str().c_str());
  std::filesystem::create_directories(o.out);
  std::string name = "codecs-" + o.input + (o.bitrates.empty() ? "" : "-rate");
  if (!o.motion.empty())
    name += "-" + std::filesystem::path(o.motion).stem().string();
  if (!o.body.empty())
    name += "-" + std::filesystem::path(o.body).filename().string();
  const std::string base = (o.out / name).string();
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();

  // The rate-distortion plots: a PSNR against bits per point, or against the measured bitrate
  // for the rate-controlled runs (log scale).
  const bool rated = !o.bitrates.empty();
  auto xof = [&](const Row& r) { return rated ? r.mbit_s() : r.bits_per_point(); };
  const std::string xlabel = rated ? "Mbit/s at 15 frames/s" : "bits per point";
  auto plot = [&](auto figure, const std::string& label, const std::string& file) {
    // The rate runs' series have longer names: a wider legend.
    const int w = rated ? 1000 : 900, h = 560, left = 80, right = rated ? 330 : 230, top = 40,
              bottom = 60;
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
    double x0 = 1e9, x1 = 0, y0 = 1e9, y1 = 0;
    for (const Row& r : rows) {
      x0 = std::min(x0, xof(r));
      x1 = std::max(x1, xof(r));
      if (figure(r).infinite < figure(r).frames) {
        y0 = std::min(y0, figure(r).mean);
        y1 = std::max(y1, figure(r).mean);
      }
    }
    const double lx0 = std::floor(std::log10(x0)), lx1 = std::ceil(std::log10(x1));
    y0 = std::floor(y0 / 5) * 5;
    y1 = std::ceil(y1 / 5) * 5 + 5;  // room for the lossless row at the top
    auto px = [&](double bpp, double psnr) {
      const double fx = (std::log10(bpp) - lx0) / std::max(1e-9, lx1 - lx0);
      const double fy = (psnr - y0) / std::max(1e-9, y1 - y0);
      return cv::Point(int(left + fx * (w - left - right)),
                       int(h - bottom - fy * (h - top - bottom)));
    };
    const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
    for (double e = lx0; e <= lx1; ++e) {
      const cv::Point a = px(std::pow(10, e), y0), b = px(std::pow(10, e), y1);
      cv::line(img, a, b, grey);
      cv::putText(img, num(std::pow(10, e), "%g"), a + cv::Point(-12, 20), cv::FONT_HERSHEY_SIMPLEX,
                  0.45, black);
    }
    for (double y = y0; y <= y1; y += 5) {
      const cv::Point a = px(std::pow(10, lx0), y), b = px(std::pow(10, lx1), y);
      cv::line(img, a, b, grey);
      cv::putText(img, num(y, "%.0f"), a + cv::Point(-35, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  black);
    }
    cv::putText(img, xlabel, cv::Point(left + (w - left - right) / 2 - 50, h - 15),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, black);
    cv::putText(img, label + ", dB (" + o.input + ")", cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX,
                0.5, black);
    const cv::Scalar colours[] = {{200, 60, 30},  {30, 130, 220}, {40, 160, 40},
                                  {150, 50, 160}, {20, 20, 200},  {120, 120, 0}};
    std::vector<std::string> codecs;
    for (const Row& r : rows)
      if (std::find(codecs.begin(), codecs.end(), r.codec) == codecs.end())
        codecs.push_back(r.codec);
    for (std::size_t k = 0; k < codecs.size(); ++k) {
      const cv::Scalar c = colours[k % 6];
      std::vector<cv::Point> pts;
      for (const Row& r : rows)
        if (r.codec == codecs[k]) {
          const bool lossless = figure(r).infinite == figure(r).frames;
          pts.push_back(px(xof(r), lossless ? y1 : figure(r).mean));
        }
      std::sort(pts.begin(), pts.end(), [](auto& a, auto& b) { return a.x < b.x; });
      for (std::size_t i = 0; i + 1 < pts.size(); ++i)
        cv::line(img, pts[i], pts[i + 1], c, 2, cv::LINE_AA);
      for (const cv::Point& p : pts)
        cv::circle(img, p, 4, c, cv::FILLED, cv::LINE_AA);
      const cv::Point legend(w - right + 15, top + 20 + 22 * int(k));
      cv::circle(img, legend, 5, c, cv::FILLED, cv::LINE_AA);
      cv::putText(img, codecs[k], legend + cv::Point(12, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black);
    }
    cv::putText(img, "top row: lossless",
                cv::Point(w - right + 15, top + 20 + 22 * int(codecs.size())),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black);
    cv::imwrite(file, img);
  };
  plot([](const Row& r) { return r.quality.psnr_db; }, "rendered PSNR", base + ".png");
  if (!o.bitrates.empty())
    plot([](const Row& r) { return r.quality.fidelity_psnr_db; }, "fidelity PSNR",
         base + "-fidelity.png");
  std::printf("\nwrote %s.md, %s.csv, %s.png\n", base.c_str(), base.c_str(), base.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--input" && has_value)
      o.input = argv[++i];
    else if (a == "--frames" && has_value)
      o.frames = std::atoi(argv[++i]);
    else if (a == "--start" && has_value)
      o.start_s = std::atof(argv[++i]);
    else if (a == "--out" && has_value)
      o.out = argv[++i];
    else if (a == "--motion" && has_value)
      o.motion = argv[++i];
    else if (a == "--body" && has_value)
      o.body = argv[++i];
    else if (a == "--only" && has_value && std::string_view(argv[i + 1]) == "skeleton")
      o.only_skeleton = true, ++i;
    else if (a == "--bitrates" && has_value) {
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ','))
        o.bitrates.push_back(std::atoi(item.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: bench_codecs [--input truth|stereo] [--motion FILE.bvh] [--body DIR] "
                   "[--frames N] [--start S] [--out DIR] [--only skeleton] "
                   "[--bitrates KBPS,...]\n");
      return 2;
    }
  }
  if ((o.input != "truth" && o.input != "stereo") || o.frames < 1) {
    std::fprintf(stderr, "bench_codecs: --input is truth or stereo, --frames at least 1\n");
    return 2;
  }
  try {
    ti::studio::StudioSettings settings;
    settings.motion_path = o.motion;
    if (!o.body.empty())
      settings.body = o.body;
    ti::test::StudioViews views(settings);
    std::vector<ti::metrics::TrueSurface> truths;
    std::vector<BenchFrame> frames = make_frames(views, o, truths);
    const BenchFrame warmup = std::move(frames.front());
    frames.erase(frames.begin());
    truths.erase(truths.begin());
    std::vector<const ti::fusion::BackProjection*> projections;
    std::vector<std::uint8_t> ids;
    for (std::size_t c = 0; c < views.projections.size(); ++c) {
      projections.push_back(views.projections[c].get());
      ids.push_back(std::uint8_t(views.rig.clusters[c].id));
    }
    std::vector<std::unique_ptr<CloudCodec>> codecs;
    const ti::core::Skeleton& skeleton = views.studios[0]->performer().skeleton();
    if (!o.bitrates.empty()) {
      // At each rate: the skeleton codec, and H.264 with 10-bit depth at three splits of the rate
      // between colour and depth (the best of them is what it has to beat).
      for (const int kbps : o.bitrates) {
        codecs.push_back(ti::bench::make_skeleton_codec_at_rate(skeleton, warmup, kbps));
        for (const double depth_share : {0.5, 0.7, 0.85}) {
          const int depth = int(std::lround(kbps * depth_share));
          codecs.push_back(ti::bench::make_h264_at_rate(
              projections, ids, ti::test::studio_fusion_settings(), kbps - depth, depth));
        }
      }
    } else {
      for (const int level : {0, 25, 50, 100})
        codecs.push_back(ti::bench::make_skeleton_codec(skeleton, warmup, level));
    }
    if (!o.only_skeleton && o.bitrates.empty()) {
      codecs.push_back(
          ti::bench::make_rgbd_rlez(projections, ids, ti::test::studio_fusion_settings()));
      for (const int bits : {7, 8, 10, 12, 14})
        codecs.push_back(ti::bench::make_draco(bits));
      for (const char* r : {"low", "med", "high"})
        codecs.push_back(ti::bench::make_pcl_octree(r));
      for (const int bits : {8, 10})
        for (const int q : {18, 26, 34, 42})
          codecs.push_back(
              ti::bench::make_h264(projections, ids, ti::test::studio_fusion_settings(), q, bits));
    }
    std::vector<Row> rows;
    {
      Row raw;
      raw.codec = "raw";
      raw.setting = "15 bytes per point";
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const BenchFrame& f = frames[i];
        raw.raw_bytes += 15.0 * double(f.cloud.size()) / double(frames.size());
        raw.points += double(f.cloud.size()) / double(frames.size());
        ti::metrics::FrameQuality fq = ti::metrics::compare_frame(f.cloud, f.cloud, {});
        // What the capture itself loses against the person.
        fq.fidelity = ti::metrics::measure_fidelity_as_captured(truths[i], f.cloud, f.cloud);
        raw.quality.add(fq);
      }
      raw.bytes = raw.raw_bytes;
      rows.push_back(raw);
    }
    for (auto& c : codecs)
      rows.push_back(run_codec(*c, frames, truths));
    char header[256];
    std::snprintf(
        header, sizeof header,
        "Studio, %s, %s body, %d frames from %.2f s, %s depth of 12 clusters fused "
        "(%.0f points per frame)",
        o.motion.empty() ? "tai-chi form"
                         : std::filesystem::path(o.motion).filename().string().c_str(),
        o.body.empty() ? "procedural" : std::filesystem::path(o.body).filename().string().c_str(),
        o.frames, o.start_s, o.input == "stereo" ? "titrinocular" : "true", rows[0].points);
    write_outputs(rows, o, header);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_codecs: %s\n", e.what());
    return 1;
  }
  return 0;
}
