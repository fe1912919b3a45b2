// The main job's two sites (pipelines/ti-demo.cpp runs site B, pipelines/ti-demo-site-b.cpp, which
// starts site A as a second process of the same program, pipelines/ti-demo-site-a.cpp); the
// command line in pipelines/ti-demo-options.cpp.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ti::studio {
class Performer;
}

namespace ti::demo {

constexpr int kClusters = 12;
constexpr int kEmptyFrames = 10;  // the empty studio, for the background model
constexpr int kFrameRate = 15;

struct Options {
  int frames = 30;
  std::filesystem::path out = "demo-output";
  int width = 320;
  std::string motion;
  std::string body;
  unsigned long long seed = 0;
  bool truth = false;
  int residual_level = 25;
  int bitrate_kbps = 0;  // > 0: tiskelenc holds this rate instead of a residual level
  int key_interval = 150;
  // The transport between the sites, all on 127.0.0.1: RTP to `port`, RTCP to port + 1, RTCP
  // back to site A on port + 5, the original clouds (for the measurement only) on port + 10.
  int port = 5400;
  double loss = 0;        // fraction of RTP packets site B drops on purpose
  int latency_ms = 150;   // site B's jitter buffer
  bool rtx = true;        // retransmission (RFC 4588) of lost packets
  int max_freeze_ms = 0;  // fail when the picture stands still longer (0: never)
  int window = -1;        // -1: when a display exists; 0: never; 1: always
  // Site B measures fidelity to the person (the decoded and the original cloud against the
  // performer's true surface) on every this many frames, from the first (0: never): it costs
  // about 0.4 s of CPU a frame.
  int fidelity_every = 5;
  // Site A keeps only the last this many PLY files of the fused clouds (0: all of them), so that
  // a long run does not fill the disk (1.8 MB a cloud at 320x240).
  int keep_clouds = 0;
  // The studio used as a real rig: site A's sources carry a calibration made from the studio's
  // rendered board capture (`calibration`, made by ti-calibrate when empty) instead of the true
  // one, the performer starts in a T-pose and the encoder measures the skeleton from it; no
  // truth is used but in the measurements.
  bool real = false;
  std::filesystem::path calibration;
  // The performer first holds this calibration pose ("t-pose", "a-pose"; "none": the motion from
  // its first frame); --real starts with a T-pose unless told otherwise.
  std::string start_pose;
  // The site link (docs/security.md): SRTP and SRTCP with the key in `key_file` (by default a
  // fresh random key that site B makes for the run and gives site A), or the clear.
  std::string key_file;
  std::string suite = "aes-cm-128-hmac-sha1-80";
  bool insecure = false;
  int rekey_delay_ms = 5000;  // from a key read on SIGHUP to sending with it
  bool site_a = false;        // this process is site A (started by site B)
  int report_fd = -1;         // site A writes its per-frame reports there
};

// CLOCK_MONOTONIC in ns: one clock for both processes, so that site B can take site A's times
// from its own.
inline std::int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Parses the command line; prints the usage and returns false when it does not hold.
bool parse_options(int argc, char** argv, Options& o);

// The command-line arguments that give site A the same options.
std::vector<std::string> site_a_arguments(const Options& o);

// The performer as the studio animates it from these options (motion, body); `description`
// gets the motion's. Throws core::Error.
std::unique_ptr<studio::Performer> make_performer(const Options& o, std::string* description);

// Site A: the studio, depth, fusion, the encoder and RTP out; the fused clouds also go to site B
// over TCP for the measurement. Writes one line per coded frame to o.report_fd:
//   "frame N key BYTES POINTS IN_NS"  (IN_NS: CLOCK_MONOTONIC when the frame entered the encoder)
// and "end FRAMES" when it is done. Returns the process's exit code.
int run_site_a(const Options& o);

// Site B: receives, decodes, measures and shows site A's stream, started by it (`self`: this
// program), prints a line every second and a summary at the end. Returns the process's exit code.
int run_site_b(Options o, const char* self);

}  // namespace ti::demo
