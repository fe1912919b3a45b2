#include "rate_control.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace ti::codec {
namespace {

// How fast the size models follow the stream (per frame coded at a rung).
constexpr double kDeltaLearning = 0.3, kKeyLearning = 0.7;
// The budget moves the window's total this much of the way back to the target each frame.
constexpr double kSteering = 0.5;

std::vector<DeltaRung> make_delta_ladder() {
  // Nominal sizes: 36 bytes of pose, 9.3 kB at level 100 on true depth growing as level^0.67
  // (3.8 kB at 25 %, 5.9 kB at 50 %), then level 100 with finer steps and better colour.
  std::vector<DeltaRung> l;
  l.push_back({0, 25, 4, 0.5, 36});
  for (const int level : {2, 4, 6, 9, 12, 16, 20, 25, 32, 40, 50, 63, 80, 100})
    l.push_back({level, 25, 4, 0.5, 36 + 9300 * std::pow(level / 100.0, 0.67)});
  const struct {
    int jpeg;
    double step, noisy, factor;
  } finer[] = {{35, 3.5, 0.45, 1.3}, {45, 3, 0.4, 1.6},    {55, 2.5, 0.35, 2.0},
               {65, 2, 0.3, 2.6},    {75, 1.5, 0.25, 3.4}, {85, 1, 0.2, 4.5}};
  for (const auto& f : finer)
    l.push_back({100, f.jpeg, f.step, f.noisy, 36 + 9300 * f.factor});
  return l;
}

std::vector<KeyRung> make_key_ladder() {
  // Nominal sizes on true depth: 20.9 kB at density 1 with the radius at JPEG 75 and the colour
  // at 50 (the defaults); the rest from the parts' measured sizes (docs/benchmarks.md).
  return {{0.5, 20, 10, 4900}, {0.75, 30, 20, 9600}, {1, 40, 25, 14600}, {1, 55, 35, 17400},
          {1, 75, 50, 20900},  {1.5, 80, 60, 30000}, {2, 85, 70, 40000}};
}

}  // namespace

const std::vector<DeltaRung>& delta_ladder() {
  static const std::vector<DeltaRung> ladder = make_delta_ladder();
  return ladder;
}

const std::vector<KeyRung>& key_ladder() {
  static const std::vector<KeyRung> ladder = make_key_ladder();
  return ladder;
}

RateController::RateController(const RateControlOptions& options) {
  set_options(options);
}

void RateController::set_options(const RateControlOptions& o) {
  if (!(o.bitrate_kbps > 0) || !(o.fps > 0) || !(o.window_s > 0) || !(o.tolerance > 0) ||
      !(o.tolerance < 1) || !(o.margin >= 0) || !(o.margin < o.tolerance))
    throw core::Error(
        "rate control: the bitrate, frame rate and window must be > 0, the tolerance in "
        "0..1 and the margin below it");
  // A new target holds from the first window after it: the frames before it count as if they
  // had been coded for it.
  if (!sizes_.empty() && o.bitrate_kbps != options_.bitrate_kbps)
    for (double& s : sizes_)
      s *= o.bitrate_kbps / options_.bitrate_kbps;
  options_ = o;
}

int RateController::window_frames() const {
  return std::max(1, int(std::lround(options_.fps * options_.window_s)));
}

double RateController::window_bytes() const {
  return options_.bitrate_kbps * 1000 / 8 * window_frames() / options_.fps;
}

double RateController::key_cap() const {
  const double r = window_bytes();
  return 2 * (options_.tolerance - options_.margin) * r + r / window_frames();
}

double RateController::history_sum(int frames) const {
  // Frames before the stream's first count as nothing.
  double sum = 0;
  const int have = int(sizes_.size());
  for (int k = 0; k < std::min(frames, have); ++k)
    sum += sizes_[std::size_t(have - 1 - k)];
  return sum;
}

double RateController::key_room() const {
  const double up = window_bytes() * (1 + options_.tolerance - options_.margin);
  return std::min(key_cap(), up - history_sum(window_frames() - 1));
}

int RateController::key_rung_for(double bytes) const {
  const std::vector<KeyRung>& ladder = key_ladder();
  int best = 0;
  for (int r = 0; r < int(ladder.size()); ++r)
    if (key_factor_ * ladder[std::size_t(r)].nominal_bytes <= bytes)
      best = r;
  return best;
}

int RateController::first_key_rung() const {
  return key_rung_for(key_room());
}

double RateController::expected_key_bytes() const {
  return std::min(key_cap(),
                  key_factor_ * key_ladder()[std::size_t(key_rung_for(key_cap()))].nominal_bytes);
}

bool RateController::key_fits(std::size_t bytes) const {
  return double(bytes) <= key_room();
}

SkelEncoderOptions RateController::key_options(const SkelEncoderOptions& base, int rung) {
  const KeyRung& k = key_ladder()[std::size_t(std::clamp(rung, 0, int(key_ladder().size()) - 1))];
  SkelEncoderOptions o = base;
  o.grid_density = k.grid_density;
  o.model_radius_quality = k.model_radius_quality;
  o.model_jpeg_quality = k.model_jpeg_quality;
  return o;
}

SkelEncoderOptions RateController::delta_options(const SkelEncoderOptions& base, int frames_to_key,
                                                 RateDecision& d) {
  const int w = window_frames();
  const double r = window_bytes(), share = r / w;
  const double up = r * (1 + options_.tolerance - options_.margin);
  const double down = r * (1 - options_.tolerance + options_.margin);
  const double before = history_sum(w - 1);
  double lo = down - before, hi = up - before;
  // The stream's first window: the frames still to come share what it lacks.
  const int left = w - int(sizes_.size());
  if (left > 1) {
    lo = 0;
    hi /= left;
  }
  if (frames_to_key >= 1 && frames_to_key < w) {
    // The key frame's window holds this frame, the frames until the key frame (planned alike)
    // and the last w - 1 - frames_to_key frames.
    const double room =
        (up - expected_key_bytes() - history_sum(w - 1 - frames_to_key)) / frames_to_key;
    hi = std::min(hi, room);
  }
  double budget = left > 1 ? (r - before) / left : share + kSteering * (r - before - share);
  // When the key frame's room and the window that ends now disagree, the window now wins: the
  // key frame then fits what is left (key_room()).
  if (lo > hi)
    hi = lo;
  budget = std::clamp(budget, lo, hi);
  d = RateDecision{};
  d.budget_bytes = budget;
  d.min_bytes = lo;
  d.target_kbps = options_.bitrate_kbps;
  // The rung expected nearest the budget within [lo, hi]; failing that, the nearest to the bound
  // it misses.
  const std::vector<DeltaRung>& ladder = delta_ladder();
  int rung = 0;
  double best = 1e300;
  for (int k = 0; k < int(ladder.size()); ++k) {
    const double e = delta_factor_ * ladder[std::size_t(k)].nominal_bytes;
    const double miss = std::max({0.0, lo - e, e - hi});
    const double cost = miss * 1e6 + std::abs(e - budget);
    if (cost < best) {
      best = cost;
      rung = k;
    }
  }
  d.rung = rung;
  const DeltaRung& g = ladder[std::size_t(rung)];
  SkelEncoderOptions o = key_options(base, key_rung_);
  o.residual_level = g.residual_level;
  o.jpeg_quality = g.jpeg_quality;
  o.depth_step_mm = g.depth_step_mm;
  o.noisy_step = g.noisy_step;
  return o;
}

void RateController::update(RateDecision& d, std::size_t bytes) {
  d.bytes = bytes;
  sizes_.push_back(double(bytes));
  actual_.push_back(double(bytes));
  while (int(sizes_.size()) > window_frames())
    sizes_.pop_front();
  while (int(actual_.size()) > window_frames())
    actual_.pop_front();
  double sum = 0;
  for (const double s : actual_)
    sum += s;
  d.window_kbps = sum * 8 / 1000 / (double(actual_.size()) / options_.fps);
  d.target_kbps = options_.bitrate_kbps;
  // The size models, in the logarithm (a frame twice as large as expected and one half as large
  // weigh alike).
  if (d.key) {
    const double ratio = double(bytes) / key_ladder()[std::size_t(d.rung)].nominal_bytes;
    key_factor_ =
        seen_key_
            ? std::exp((1 - kKeyLearning) * std::log(key_factor_) + kKeyLearning * std::log(ratio))
            : ratio;
    seen_key_ = true;
    key_rung_ = d.rung;
  } else if (d.rung > 0) {
    const double ratio = double(bytes) / delta_ladder()[std::size_t(d.rung)].nominal_bytes;
    delta_factor_ = seen_delta_ ? std::exp((1 - kDeltaLearning) * std::log(delta_factor_) +
                                           kDeltaLearning * std::log(ratio))
                                : ratio;
    seen_delta_ = true;
  }
}

void encode_at_rate(SkelEncoder& encoder, RateController& rate, const SkelEncoderOptions& base,
                    const core::PointCloud& cloud, const core::Pose& pose, bool key,
                    int frames_to_key, std::vector<std::uint8_t>& out, SkelEncodeStats& stats,
                    RateDecision& decision) {
  int rung = -1;  // of the key ladder, once a key frame is being coded
  if (key || !encoder.has_model()) {
    rung = rate.first_key_rung();
    encoder.set_options(RateController::key_options(base, rung));
    encoder.encode(cloud, pose, true, out, &stats);
  } else {
    encoder.set_options(rate.delta_options(base, frames_to_key, decision));
    encoder.encode(cloud, pose, false, out, &stats);
    if (stats.key)  // the encoder refreshed the model (a link that had no grid)
      rung = rate.last_key_rung();
  }
  if (stats.key) {
    // Down the key ladder until the frame fits, each try aimed by the last one's size.
    const std::vector<KeyRung>& ladder = key_ladder();
    while (!rate.key_fits(out.size()) && rung > 0) {
      const double factor = double(out.size()) / ladder[std::size_t(rung)].nominal_bytes;
      int next = 0;
      for (int r = 0; r < rung; ++r)
        if (factor * ladder[std::size_t(r)].nominal_bytes <= rate.key_room())
          next = r;
      rung = next;
      encoder.set_next_frame_number(stats.frame_number);
      encoder.set_options(RateController::key_options(base, rung));
      encoder.encode(cloud, pose, true, out, &stats);
    }
    decision = RateDecision{};
    decision.key = true;
    decision.rung = rung;
    decision.budget_bytes = rate.key_room();  // what the frame had
  }
  rate.update(decision, out.size());
}

}  // namespace ti::codec
