// Site B of the main job (pipelines/ti-demo.cpp): its state, which its pipelines' callbacks
// (ti-demo-site-b.cpp) and its report (ti-demo-report.h) share.
#pragma once

#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "studio/performer.h"
#include "ti-demo.h"

namespace ti::demo {

constexpr int kViewWidth = 320, kViewHeight = 240;  // each half of the side-by-side video

// Every queue of site B is bounded, so that a machine too slow for the measurement drops frames
// from it (counted) instead of piling them up: a cloud waits at most kPairWindow frames for its
// other half (decoded or original), and a pair goes to the measurement only while fewer than
// kMeasureBacklog pairs wait at its input; inside the measurement each queue holds
// kMeasureQueue frames.
constexpr std::size_t kPairWindow = 45;
constexpr std::uint64_t kMeasureBacklog = 1;
constexpr int kMeasureQueue = 2;

// What site A reported of one coded frame.
struct Coded {
  bool key = false;
  std::uint64_t bytes = 0, points = 0;
  std::int64_t in_ns = 0;
};

// The sums over all the frames site A reported, kept as the reports come (the reports themselves
// only until their frame is decoded or known lost).
struct CodedTotals {
  std::size_t frames = 0;
  int keys = 0;
  double bytes = 0, raw_bytes = 0;
  std::int64_t last_in_ns = 0;  // when the last frame entered the encoder
};

// One second of the run at site B.
struct Second {
  struct Decoded {
    std::uint64_t frame;
    std::int64_t at_ns;  // when it left the decoder
  };
  std::vector<Decoded> decoded;
  std::vector<double> psnr_db;
  std::vector<double> fidelity_db, captured_fidelity_db;  // of the frames measured for it
};

// Fidelity to the person of the frames measured for it: the decoded cloud's and the original's
// (fused at site A) rendered PSNR against the true surface, full and foreground, and their
// points' distance to it.
struct Fidelity {
  std::vector<double> psnr_db, foreground_db, mean_mm, p95_mm;
  void add(const GstStructure* s, const char* prefix) {
    double v[4];
    const char* fields[4] = {"fidelity-psnr-db", "fidelity-foreground-psnr-db", "surface-mean-mm",
                             "surface-p95-mm"};
    for (int k = 0; k < 4; ++k)
      if (!gst_structure_get_double(s, (std::string(prefix) + fields[k]).c_str(), &v[k]) ||
          !std::isfinite(v[k]))
        return;
    psnr_db.push_back(v[0]);
    foreground_db.push_back(v[1]);
    mean_mm.push_back(v[2]);
    p95_mm.push_back(v[3]);
  }
};

// Site B's state. The appsink callbacks run on streaming threads, the rest on the main loop;
// `lock` guards what both touch.
struct SiteB {
  Options options;
  std::atomic<int> site_a_pid{0};                 // for passing SIGHUP on
  std::string link_description, link_statistics;  // for the summary
  GMainLoop* loop = nullptr;
  GstElement* receiver = nullptr;
  GstElement* measure = nullptr;
  GstAppSrc* original_src = nullptr;
  GstAppSrc* decoded_src = nullptr;

  std::mutex lock;
  std::map<std::uint64_t, GstSample*> originals;  // waiting for their decoded frame
  std::map<std::uint64_t, GstSample*> decoded;    // waiting for their original
  std::uint64_t originals_received = 0, decoded_received = 0, paired = 0, lost = 0;
  // Decoded frames left out of the measurement: the machine was too slow for it (its input
  // backlog was full, or the frame's other half came too late).
  std::uint64_t not_measured = 0;
  std::int64_t last_decoded_ns = 0;  // when the last frame left the decoder
  // The longest run of frames that did not arrive between two that did (or before the first):
  // how long the picture stood still.
  std::int64_t last_decoded = -1;
  std::uint64_t longest_gap = 0;
  bool original_caps_set = false, decoded_caps_set = false;
  bool originals_ended = false;
  Second second;

  // Main loop only.
  std::map<std::uint64_t, Coded> coded;  // from site A's reports, until decoded or lost
  CodedTotals coded_totals;
  std::string report_buffer;
  bool site_a_exited = false, finishing = false;
  int site_a_status = -1;
  std::int64_t coded_total = -1;  // from site A's "end" line
  std::vector<double> latencies_ms, psnrs_db, foreground_psnrs_db;
  Fidelity fidelity, captured_fidelity;
  // The performer as site A's studio animates it, for the true surface (streaming threads,
  // under `lock`), and the frames it was attached to.
  std::unique_ptr<studio::Performer> performer;
  std::shared_ptr<const std::vector<std::array<int, 3>>> triangles;
  std::uint64_t surfaces = 0;
  int seconds = 0;
  std::int64_t start_ns = 0;
  std::int64_t finish_deadline_ns = 0, last_report_ns = 0;
  bool measure_done = false, ok = true;
  // Set once site A has exited and the measurement is ending: the pairs still queued in the
  // measurement are dropped (counted as not measured), so that the run ends within a pair's
  // time of its last frame however far behind the measurement is. Read by pad probes.
  std::atomic<bool> discarding{false};
  std::string error;
  guint64 key_requests = 0;
};

}  // namespace ti::demo
