// Site B's report (pipelines/ti-demo.cpp): the line of statistics every second and the summary
// of both sites at the end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "ti-demo-site-b.h"

namespace ti::demo {

double mean(const std::vector<double>& v);
double median(std::vector<double> v);
double percentile(std::vector<double> v, double q);

// The run's counts so far.
struct Totals {
  std::uint64_t decoded = 0, lost = 0, originals = 0, not_measured = 0;
};

// The line of one second `s` of the run; adds the second's latencies to b.latencies_ms and
// forgets site A's reports of the frames decoded (or lost) by then.
void print_second(SiteB& b, const Second& s, const Totals& totals);

// What the summary found.
struct Summary {
  std::size_t coded = 0;  // frames site A coded
  double freeze_ms = 0;   // the longest the picture stood still
  std::uintmax_t video_bytes = 0;
};

// The summary of both sites after a run of `seconds` that wrote `video` (b.longest_gap then counts
// the frames after the last one decoded too).
Summary print_summary(SiteB& b, double seconds, const std::filesystem::path& video);

}  // namespace ti::demo
