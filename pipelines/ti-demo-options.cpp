// ti-demo's command line (ti-demo.h): parsing it, and the arguments that give site A the same.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "secure/master_key.h"
#include "studio/calibration_pose.h"
#include "ti-demo.h"

namespace ti::demo {

// Long as one piece: one branch per option, then the checks, in the order of the usage line.
bool parse_options(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--frames" && (v = value())) {
      o.frames = std::atoi(v);
    } else if (a == "--out" && (v = value())) {
      o.out = v;
    } else if (a == "--width" && (v = value())) {
      o.width = std::atoi(v);
    } else if (a == "--motion" && (v = value())) {
      o.motion = v;
    } else if (a == "--body" && (v = value())) {
      o.body = v;
    } else if (a == "--seed" && (v = value())) {
      o.seed = std::strtoull(v, nullptr, 10);
    } else if (a == "--truth") {
      o.truth = true;
    } else if (a == "--real") {
      o.real = true;
    } else if (a == "--calibration" && (v = value())) {
      o.calibration = v;
    } else if (a == "--start-pose" && (v = value())) {
      o.start_pose = v;
    } else if (a == "--residual-level" && (v = value())) {
      o.residual_level = std::atoi(v);
    } else if (a == "--bitrate" && (v = value())) {
      o.bitrate_kbps = std::atoi(v);
    } else if (a == "--key-frame-interval" && (v = value())) {
      o.key_interval = std::atoi(v);
    } else if (a == "--port" && (v = value())) {
      o.port = std::atoi(v);
    } else if (a == "--loss" && (v = value())) {
      o.loss = std::atof(v);
    } else if (a == "--latency" && (v = value())) {
      o.latency_ms = std::atoi(v);
    } else if (a == "--max-freeze" && (v = value())) {
      o.max_freeze_ms = std::atoi(v);
    } else if (a == "--fidelity-every" && (v = value())) {
      o.fidelity_every = std::atoi(v);
    } else if (a == "--keep-clouds" && (v = value())) {
      o.keep_clouds = std::atoi(v);
    } else if (a == "--key-file" && (v = value())) {
      o.key_file = v;
    } else if (a == "--suite" && (v = value())) {
      o.suite = v;
    } else if (a == "--rekey-delay" && (v = value())) {
      o.rekey_delay_ms = std::atoi(v);
    } else if (a == "--insecure") {
      o.insecure = true;
    } else if (a == "--no-rtx") {
      o.rtx = false;
    } else if (a == "--window") {
      o.window = 1;
    } else if (a == "--no-window") {
      o.window = 0;
    } else if (a == "--site-a") {
      o.site_a = true;
    } else if (a == "--report-fd" && (v = value())) {
      o.report_fd = std::atoi(v);
    } else {
      std::fprintf(stderr,
                   "usage: ti-demo [--frames N] [--out DIR] [--width W] [--motion FILE.bvh] "
                   "[--body procedural|procedural-fine|MAKEHUMAN_DIR] [--seed S] [--truth] "
                   "[--real [--calibration RIG.yaml]] [--start-pose none|t-pose|a-pose] "
                   "[--residual-level 0..100 | --bitrate KBPS] [--key-frame-interval K] "
                   "[--port P] [--loss F] "
                   "[--latency MS] [--max-freeze MS] [--no-rtx] [--fidelity-every N] "
                   "[--keep-clouds N] [--window|--no-window] "
                   "[--key-file FILE [--suite SUITE] | --insecure] [--rekey-delay MS]\n");
      return false;
    }
  }
  if (o.start_pose.empty())
    o.start_pose = o.real ? "t-pose" : "none";
  if (!studio::calibration_pose_from_name(o.start_pose) || (o.real && o.start_pose == "none")) {
    std::fprintf(stderr,
                 "ti-demo: --start-pose is none, t-pose or a-pose (not none with --real)\n");
    return false;
  }
  if (!secure::suite_from_name(o.suite) || (o.insecure && !o.key_file.empty()) ||
      o.rekey_delay_ms < 0 || o.rekey_delay_ms > 600000) {
    std::fprintf(stderr,
                 "ti-demo: --suite is aes-cm-128-hmac-sha1-80, aes-256-cm-hmac-sha1-80, "
                 "aead-aes-128-gcm or aead-aes-256-gcm, --insecure goes without --key-file, and "
                 "--rekey-delay is 0..600000 ms\n");
    return false;
  }
  if (o.frames < 1 || o.width < 64 || o.width > 1280 || o.width % 4 || o.residual_level < 0 ||
      o.residual_level > 100 || o.bitrate_kbps < 0 || o.bitrate_kbps > 1000000 ||
      o.key_interval < 0 || o.port < 1024 || o.port > 65520 || !(o.loss >= 0 && o.loss < 1) ||
      o.latency_ms < 0 || o.latency_ms > 10000 || o.fidelity_every < 0 || o.keep_clouds < 0) {
    std::fprintf(stderr,
                 "ti-demo: need --frames >= 1, --width a multiple of 4 in 64..1280, "
                 "--residual-level in 0..100, --bitrate in 0..1000000, --key-frame-interval >= 0, "
                 "--port in 1024..65520, "
                 "--loss in [0, 1), --latency in 0..10000 ms, --fidelity-every >= 0 and "
                 "--keep-clouds >= 0\n");
    return false;
  }
  return true;
}

std::vector<std::string> site_a_arguments(const Options& o) {
  std::vector<std::string> a = {"--site-a",
                                "--frames",
                                std::to_string(o.frames),
                                "--out",
                                o.out.string(),
                                "--width",
                                std::to_string(o.width),
                                "--seed",
                                std::to_string(o.seed),
                                "--residual-level",
                                std::to_string(o.residual_level),
                                "--bitrate",
                                std::to_string(o.bitrate_kbps),
                                "--key-frame-interval",
                                std::to_string(o.key_interval),
                                "--port",
                                std::to_string(o.port),
                                "--keep-clouds",
                                std::to_string(o.keep_clouds)};
  if (!o.motion.empty())
    a.insert(a.end(), {"--motion", o.motion});
  if (!o.body.empty())
    a.insert(a.end(), {"--body", o.body});
  if (o.truth)
    a.push_back("--truth");
  if (o.real)
    a.insert(a.end(), {"--real", "--calibration", o.calibration.string()});
  a.insert(a.end(), {"--start-pose", o.start_pose});
  if (!o.rtx)
    a.push_back("--no-rtx");
  if (o.insecure)
    a.push_back("--insecure");
  else
    a.insert(a.end(), {"--key-file", o.key_file, "--suite", o.suite, "--rekey-delay",
                       std::to_string(o.rekey_delay_ms)});
  return a;
}

}  // namespace ti::demo
