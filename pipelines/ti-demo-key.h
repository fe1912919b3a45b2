// The main job's site link protection (docs/security.md): the key both sites share, the key
// roll-over on SIGHUP, and the link's statistics for the summary.
#pragma once

#include <gst/gst.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "gst/srtp_link.h"
#include "ti-demo.h"

namespace ti::demo {

// The key of a run: the user's (--key-file), checked now; or, by default, a fresh random one in
// a directory of this run's own (removed with it) that site A is given too. Nothing with
// --insecure. `fresh` tells which.
class RunKey {
 public:
  RunKey() = default;
  ~RunKey();
  RunKey(const RunKey&) = delete;
  RunKey& operator=(const RunKey&) = delete;

  // Sets o.key_file to the fresh key's file when the user gave none. False, with the problem
  // printed, when the user's file is refused or a fresh key cannot be made.
  bool prepare(Options& o);
  // A fresh key only: a new random key in its file, for a roll-over. False when it cannot.
  bool renew(const Options& o);
  bool fresh() const { return !dir_.empty(); }

 private:
  std::filesystem::path dir_;
};

// The link settings of these options ("" key file with --insecure).
gst::SrtpLink site_link(const Options& o);

// One line on the link's protection, for the start of a run.
std::string describe_link(const Options& o, const RunKey& key);

// Reads the key file again in every tisrtpenc and tisrtpdec in `pipeline` (their reload-key
// signal): a roll-over. Returns how many failed (each posts a warning naming the problem).
int reload_keys(GstElement* pipeline);

// The tisrtpdec statistics of `pipeline` summed, as one line for the summary ("" when it has
// none).
std::string link_statistics(GstElement* pipeline);

// Calls `on_hangup` on a thread of its own for every SIGHUP the process gets while it lives.
// Made before any other thread (GStreamer's), so that SIGHUP is blocked in all of them.
class HangupWatcher {
 public:
  explicit HangupWatcher(std::function<void()> on_hangup);
  ~HangupWatcher();
  HangupWatcher(const HangupWatcher&) = delete;
  HangupWatcher& operator=(const HangupWatcher&) = delete;

 private:
  std::function<void()> on_hangup_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace ti::demo
