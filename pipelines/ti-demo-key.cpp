// The main job's site link protection (ti-demo-key.h).
#include "ti-demo-key.h"

#include <pthread.h>
#include <signal.h>
#include <stdlib.h>

#include <array>
#include <cstdio>
#include <system_error>

#include "core/error.h"
#include "secure/master_key.h"
#include "secure/srtp_session.h"

namespace ti::demo {

namespace fs = std::filesystem;

namespace {

secure::SrtpSuite suite_of(const Options& o) {
  return secure::suite_from_name(o.suite).value_or(secure::SrtpSuite::aes_cm_128_hmac_sha1_80);
}

// Every element of `pipeline` (in bins too) made by the factory `factory`, given to `f`.
template <class F>
void for_each_element(GstElement* pipeline, std::string_view factory, F&& f) {
  GstIterator* it = gst_bin_iterate_recurse(GST_BIN(pipeline));
  GValue item = G_VALUE_INIT;
  while (gst_iterator_next(it, &item) == GST_ITERATOR_OK) {
    auto* e = GST_ELEMENT(g_value_get_object(&item));
    GstElementFactory* made_by = gst_element_get_factory(e);
    if (made_by && factory == GST_OBJECT_NAME(made_by))
      f(e);
    g_value_reset(&item);
  }
  g_value_unset(&item);
  gst_iterator_free(it);
}

}  // namespace

RunKey::~RunKey() {
  if (dir_.empty())
    return;
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

bool RunKey::prepare(Options& o) {
  if (o.insecure)
    return true;
  const secure::SrtpSuite suite = suite_of(o);
  try {
    if (!o.key_file.empty()) {
      secure::read_key_file(o.key_file, suite);  // refused now rather than by both sites
      return true;
    }
    const char* runtime = std::getenv("XDG_RUNTIME_DIR");
    std::string base = (runtime && *runtime ? fs::path(runtime) : fs::temp_directory_path()) /
                       "ti-demo-key-XXXXXX";
    if (!mkdtemp(base.data()))  // a directory only this user can enter (0700)
      throw core::Error("cannot make a directory for the run's key in " + base);
    dir_ = base;
    o.key_file = (dir_ / "site.key").string();
    secure::write_key_file(o.key_file, secure::random_key(suite), suite);
  } catch (const core::Error& e) {
    std::fprintf(stderr, "ti-demo: %s\n", e.what());
    return false;
  }
  return true;
}

bool RunKey::renew(const Options& o) {
  if (dir_.empty())
    return false;
  const secure::SrtpSuite suite = suite_of(o);
  const fs::path next = dir_ / "site.key.next";
  try {
    std::error_code ec;
    fs::remove(next, ec);
    secure::write_key_file(next, secure::random_key(suite), suite);
    fs::rename(next, o.key_file);  // both sites read the new file whole, or the old one
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ti-demo: cannot renew the run's key: %s\n", e.what());
    return false;
  }
  return true;
}

gst::SrtpLink site_link(const Options& o) {
  if (o.insecure)
    return {};
  return {o.key_file, o.suite, o.rekey_delay_ms};
}

std::string describe_link(const Options& o, const RunKey& key) {
  if (o.insecure)
    return "IN THE CLEAR (--insecure): neither encrypted nor authenticated";
  const std::string suite(secure::suite_name(suite_of(o)));
  return "SRTP and SRTCP, " + suite + ", with " +
         (key.fresh() ? std::string("a fresh random key for this run")
                      : "the key in " + o.key_file) +
         " (SIGHUP: a key roll-over)";
}

int reload_keys(GstElement* pipeline) {
  int failed = 0;
  for (const char* factory : {"tisrtpdec", "tisrtpenc"})  // accept the new key before sending it
    for_each_element(pipeline, factory, [&](GstElement* e) {
      gboolean ok = FALSE;
      g_signal_emit_by_name(e, "reload-key", &ok);
      failed += !ok;
    });
  return failed;
}

std::string link_statistics(GstElement* pipeline) {
  std::array<guint64, secure::kSrtpDropKinds> dropped{};
  guint64 passed = 0, rollovers = 0;
  int decoders = 0;
  for_each_element(pipeline, "tisrtpdec", [&](GstElement* e) {
    GstStructure* s = nullptr;
    g_object_get(e, "stats", &s, nullptr);
    if (!s)
      return;
    guint64 v = 0;
    if (gst_structure_get_uint64(s, "passed", &v))
      passed += v;
    for (std::size_t k = 0; k < secure::kSrtpDropKinds; ++k)
      if (gst_structure_get_uint64(s, secure::drop_name(secure::SrtpDrop(k)), &v))
        dropped[k] += v;
    guint64 r = 0;
    if (gst_structure_get_uint64(s, "rollovers", &r))
      rollovers = std::max(rollovers, r);
    gst_structure_free(s);
    ++decoders;
  });
  if (decoders == 0)
    return "";
  std::string line = std::to_string(passed) + " packets authenticated; dropped:";
  for (std::size_t k = 0; k < secure::kSrtpDropKinds; ++k)
    line += std::string(k ? "," : "") + " " + std::to_string(dropped[k]) + " " +
            secure::drop_name(secure::SrtpDrop(k));
  return line + "; " + std::to_string(rollovers) + " key roll-over(s)";
}

HangupWatcher::HangupWatcher(std::function<void()> on_hangup) : on_hangup_(std::move(on_hangup)) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this, set] {
    for (;;) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0 || stopping_)
        return;
      on_hangup_();
    }
  });
}

HangupWatcher::~HangupWatcher() {
  stopping_ = true;
  pthread_kill(thread_.native_handle(), SIGHUP);
  thread_.join();
}

}  // namespace ti::demo
