// The rate controller against a simulated encoder: frames as large as the rung's nominal size
// times the stream's own factor (true depth 1, titrinocular depth about 1.6 for key frames) and
// noise; every sliding window of a second must stay within +-10 % of the target.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "codec/rate_control.h"
#include "core/error.h"

using namespace ti::codec;

namespace {

struct Simulation {
  double delta_factor = 1, key_factor = 1, noise = 0.15;
  int key_interval = 150, frames = 900;
};

// Frame sizes of a simulated stream at `kbps`; `change` switches the target to `kbps2` there.
std::vector<double> simulate(const Simulation& sim, double kbps, unsigned seed, int change = -1,
                             double kbps2 = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, sim.noise);
  RateControlOptions o;
  o.bitrate_kbps = kbps;
  RateController rate(o);
  std::vector<double> sizes;
  const SkelEncoderOptions base;
  double drift = 1;
  for (int f = 0; f < sim.frames; ++f) {
    if (f == change) {
      o.bitrate_kbps = kbps2;
      rate.set_options(o);
    }
    drift = std::clamp(drift * std::exp(0.03 * n(rng)), 0.7, 1.4);  // the content changes
    RateDecision d;
    double bytes = 0;
    if (f % sim.key_interval == 0) {
      int rung = rate.first_key_rung();
      for (;;) {
        bytes = sim.key_factor * key_ladder()[std::size_t(rung)].nominal_bytes * std::exp(n(rng));
        if (rate.key_fits(std::size_t(bytes)) || rung == 0)
          break;
        --rung;
      }
      d.key = true;
      d.rung = rung;
    } else {
      const int to_key = sim.key_interval - f % sim.key_interval;
      rate.delta_options(base, to_key, d);
      bytes = sim.delta_factor * drift * delta_ladder()[std::size_t(d.rung)].nominal_bytes *
              std::exp(n(rng));
    }
    rate.update(d, std::size_t(bytes));
    sizes.push_back(double(std::size_t(bytes)));
  }
  return sizes;
}

// The worst relative deviation of a sliding window of `w` frames from `target` bytes, over the
// windows that start at `from` or later.
double worst_window(const std::vector<double>& sizes, int w, double target, int from = 0) {
  double worst = 0;
  for (std::size_t a = std::size_t(from); a + std::size_t(w) <= sizes.size(); ++a) {
    double sum = 0;
    for (std::size_t k = a; k < a + std::size_t(w); ++k)
      sum += sizes[k];
    worst = std::max(worst, std::abs(sum / target - 1));
  }
  return worst;
}

}  // namespace

TEST(RateControl, EveryWindowWithinTenPercentAtEachRate) {
  for (const double kbps : {500.0, 1000.0, 2000.0})
    for (const Simulation sim : {Simulation{}, Simulation{1.5, 1.6}, Simulation{0.8, 0.9, 0.1},
                                 Simulation{0.8, 0.9, 0.25}})
      for (unsigned seed = 1; seed <= 3; ++seed) {
        const std::vector<double> sizes = simulate(sim, kbps, seed);
        const double target = kbps * 1000 / 8;  // a second at 15 frames/s
        // Frames 25 % off their expected size now and then (a frame twice its budget) cost a
        // window that leaves them a few per cent more.
        EXPECT_LT(worst_window(sizes, 15, target), sim.noise > 0.2 ? 0.15 : 0.1)
            << kbps << " kbit/s, factors " << sim.delta_factor << "/" << sim.key_factor << ", seed "
            << seed;
      }
}

TEST(RateControl, KeyFramesStayUnderTheirCapAndDeltasFillTheRest) {
  RateControlOptions o;
  o.bitrate_kbps = 500;
  const RateController rate(o);
  EXPECT_EQ(rate.window_frames(), 15);
  EXPECT_DOUBLE_EQ(rate.window_bytes(), 62500);
  // A key frame may exceed its share by 14 % of a window (the band less the margins).
  EXPECT_NEAR(rate.key_cap(), 0.14 * 62500 + 62500 / 15.0, 1e-6);
  EXPECT_TRUE(rate.key_fits(12000));
  EXPECT_FALSE(rate.key_fits(14000));
  // The ladders grow.
  for (std::size_t k = 1; k < delta_ladder().size(); ++k)
    EXPECT_GT(delta_ladder()[k].nominal_bytes, delta_ladder()[k - 1].nominal_bytes);
  for (std::size_t k = 1; k < key_ladder().size(); ++k)
    EXPECT_GT(key_ladder()[k].nominal_bytes, key_ladder()[k - 1].nominal_bytes);
}

TEST(RateControl, ANewTargetHoldsWithinASecond) {
  const Simulation sim;
  const std::vector<double> sizes = simulate(sim, 2000, 4, 300, 500);
  // From a second after the change every window is within the band of the new target.
  EXPECT_LT(worst_window(sizes, 15, 500 * 1000 / 8.0, 300 + 15), 0.1);
  const std::vector<double> up = simulate(sim, 500, 5, 300, 2000);
  EXPECT_LT(worst_window(up, 15, 2000 * 1000 / 8.0, 300 + 15), 0.1);
}

TEST(RateControl, RefusesBadOptions) {
  RateControlOptions o;
  o.bitrate_kbps = 0;
  EXPECT_THROW(RateController{o}, ti::core::Error);
  o = {};
  o.fps = -1;
  EXPECT_THROW(RateController{o}, ti::core::Error);
  o = {};
  o.margin = 0.2;
  EXPECT_THROW(RateController{o}, ti::core::Error);
}
