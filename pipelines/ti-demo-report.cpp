#include "ti-demo-report.h"

#include <gst/gst.h>

#include <algorithm>
#include <cstdio>

namespace ti::demo {

namespace fs = std::filesystem;

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v)
    sum += x;
  return v.empty() ? 0 : sum / double(v.size());
}

double median(std::vector<double> v) {
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double percentile(std::vector<double> v, double q) {
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
}

void print_second(SiteB& b, const Second& s, const Totals& totals) {
  double bytes = 0, raw = 0;
  int keys = 0;
  std::vector<double> latency;
  for (const Second::Decoded& d : s.decoded) {
    auto c = b.coded.find(d.frame);
    if (c == b.coded.end())
      continue;
    bytes += double(c->second.bytes);
    raw += 15.0 * double(c->second.points);
    keys += c->second.key;
    if (c->second.in_ns > 0) {
      latency.push_back(double(d.at_ns - c->second.in_ns) / 1e6);
      b.latencies_ms.push_back(latency.back());
    }
  }
  if (!s.decoded.empty())
    b.coded.erase(b.coded.begin(), b.coded.upper_bound(s.decoded.back().frame));
  if (!s.decoded.empty() || !s.psnr_db.empty()) {
    std::printf("  %3d s: %2zu frames/s (%d key), %6.0f kbit/s", b.seconds, s.decoded.size(), keys,
                bytes * 8 / 1e3);
    if (bytes > 0)
      std::printf(", ratio %4.0f:1", raw / bytes);
    if (!s.psnr_db.empty())
      std::printf(", PSNR %.2f dB", mean(s.psnr_db));
    if (!s.fidelity_db.empty())
      std::printf(", fidelity %.2f dB (captured %.2f)", mean(s.fidelity_db),
                  mean(s.captured_fidelity_db));
    if (!latency.empty())
      std::printf(", latency %.0f ms (max %.0f)", median(latency),
                  *std::max_element(latency.begin(), latency.end()));
    std::printf("; frame %" G_GUINT64_FORMAT " of %d, %" G_GUINT64_FORMAT " lost",
                s.decoded.empty() ? totals.decoded : s.decoded.back().frame + 1, b.options.frames,
                totals.lost);
    if (totals.not_measured > 0)
      std::printf(", %" G_GUINT64_FORMAT " not measured", totals.not_measured);
    std::printf("\n");
  } else {
    std::printf("  %3d s: waiting (%" G_GUINT64_FORMAT " frames decoded, %" G_GUINT64_FORMAT
                " originals)\n",
                b.seconds, totals.decoded, totals.originals);
  }
  std::fflush(stdout);
}

Summary print_summary(SiteB& b, double seconds, const fs::path& video) {
  const double bytes = b.coded_totals.bytes, raw = b.coded_totals.raw_bytes;
  const int keys = b.coded_totals.keys;
  const std::size_t coded = b.coded_totals.frames;
  // The frames after the last one decoded are lost too.
  if (coded > std::size_t(b.last_decoded + 1))
    b.lost += coded - std::size_t(b.last_decoded + 1);
  std::printf("summary: site A coded %zu frames (%d key frames), site B decoded %" G_GUINT64_FORMAT
              " (%" G_GUINT64_FORMAT " lost, %" G_GUINT64_FORMAT " key frame requests) in %.1f s\n",
              coded, keys, b.decoded_received, b.lost, b.key_requests, seconds);
  // The frames after the last one decoded count too (all of them when none was).
  if (coded > std::size_t(b.last_decoded + 1))
    b.longest_gap = std::max<std::uint64_t>(b.longest_gap, coded - std::size_t(b.last_decoded + 1));
  const double freeze_ms = 1e3 * double(b.longest_gap) / kFrameRate;
  std::printf("  longest run of frames that did not arrive: %" G_GUINT64_FORMAT
              " (the picture stood still for %.0f ms)\n",
              b.longest_gap, freeze_ms);
  if (coded)
    std::printf("  stream: %.1f kB per frame, ratio %.0f:1, %.0f kbit/s at %d frames/s\n",
                bytes / double(coded) / 1e3, bytes > 0 ? raw / bytes : 0.0,
                bytes * 8 / 1e3 * kFrameRate / double(coded), kFrameRate);
  if (b.not_measured > 0)
    std::printf("  measured: %" G_GUINT64_FORMAT " of the %" G_GUINT64_FORMAT
                " frames decoded; %" G_GUINT64_FORMAT
                " left out, the machine being too slow for the measurement (its queues are "
                "bounded)\n",
                b.paired, b.decoded_received, b.not_measured);
  if (!b.psnrs_db.empty())
    std::printf(
        "  rendered PSNR, decoded against site A's fused clouds: %.2f dB (foreground %.2f "
        "dB) over %zu frames\n",
        mean(b.psnrs_db), mean(b.foreground_psnrs_db), b.psnrs_db.size());
  const auto print_fidelity = [](const char* what, const Fidelity& f) {
    std::printf(
        "    %s: %.2f dB (foreground %.2f dB), %.1f / %.1f mm from the surface (mean / "
        "95th percentile)\n",
        what, mean(f.psnr_db), mean(f.foreground_db), mean(f.mean_mm), mean(f.p95_mm));
  };
  if (!b.fidelity.psnr_db.empty()) {
    std::printf("  fidelity to the person (rendered against the true surface, %zu frames):\n",
                b.fidelity.psnr_db.size());
    print_fidelity("decoded", b.fidelity);
    print_fidelity("captured (site A's fused clouds)", b.captured_fidelity);
  }
  if (!b.latencies_ms.empty())
    std::printf(
        "  latency, encoder input at site A to decoder output at site B: median %.1f ms, "
        "95th percentile %.1f ms, max %.1f ms\n",
        median(b.latencies_ms), percentile(b.latencies_ms, 0.95),
        *std::max_element(b.latencies_ms.begin(), b.latencies_ms.end()));
  std::printf("  site link: %s%s%s\n", b.link_description.c_str(),
              b.link_statistics.empty() ? "" : "; ", b.link_statistics.c_str());
  const auto video_bytes = fs::exists(video) ? fs::file_size(video) : 0;
  std::printf("  video: %s (original | decoded, %dx%d, %" G_GUINT64_FORMAT " frames, %ju bytes)\n",
              video.string().c_str(), 2 * kViewWidth, kViewHeight, b.paired,
              std::uintmax_t(video_bytes));
  const std::int64_t now = monotonic_ns();
  if (b.last_decoded_ns > 0)
    std::printf(
        "  end: this summary %.1f s after the last frame left the decoder (%.1f s after site A "
        "coded it)\n",
        double(now - b.last_decoded_ns) / 1e9,
        b.coded_totals.last_in_ns > 0 ? double(now - b.coded_totals.last_in_ns) / 1e9 : 0.0);
  return {coded, freeze_ms, std::uintmax_t(video_bytes)};
}

}  // namespace ti::demo
