// ti-serve: one site's skeleton stream to many viewers, over RTSP (gst-rtsp-server) and to web
// pages (libsoup's HTTP and WebSocket server). The parts: the hub (ti-serve-hub.cpp) fans the
// coded frames out to every viewer, each joining at once from the join cache; the source
// (ti-serve.cpp) is a live studio site or a recording; ti-serve-rtsp.cpp and ti-serve-web.cpp
// are the two kinds of viewers. docs/serving.md says how to use it.
#pragma once

#include <gst/gst.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "codec/join_cache.h"

namespace ti::serve {

struct Options {
  std::string address = "127.0.0.1";  // where both servers listen
  int rtsp_port = 8554;
  int http_port = 8080;  // 0: no web server
  long frames = 0;       // stop after this many frames (0: run until interrupted)
  std::string replay;    // a recording (gdppay of application/x-ti-skel) instead of the studio
  std::string web_root;  // the viewer page's files
  // The live studio site.
  bool stereo = false;  // titrinocular depth instead of the studio's true depth
  int width = 320;
  int residual_level = 25;
  int key_interval = 15;
  int bitrate_kbps = 0;
  bool quiet = false;
};

// One viewer of the stream (an RTSP session's media, a web page's WebSocket).
class Viewer {
 public:
  virtual ~Viewer() = default;
  // Takes the next frame, from the source's thread with the hub's lock held: it must not
  // block. Returns false when the viewer cannot take it now (it fell behind); the hub then
  // sends it nothing more until it can join again at a key frame.
  virtual bool deliver(const codec::SharedFrame& frame, codec::SkelFrameType type) = 0;
  // The stream has ended (from the source's thread).
  virtual void end() = 0;
  virtual const char* kind() const = 0;  // "rtsp" or "web"
};

struct HubStats {
  std::uint64_t frames = 0, key_frames = 0, bytes = 0;
  std::uint64_t joins = 0, resyncs = 0, key_requests = 0, encoder_key_requests = 0;
  int rtsp_viewers = 0, web_viewers = 0;
};

class FrameHub {
 public:
  // ask_key_frame: asks the source for a key frame (a live encoder); empty for a recording,
  // whose viewers are resent the join cache instead.
  explicit FrameHub(std::function<void()> ask_key_frame);

  // The source's next frame (any thread). Bytes that are not a frame are dropped with a
  // warning.
  void publish(codec::SharedFrame frame);
  // A viewer joins: it gets the join cache now when there is one, else it waits for the next
  // key frame (which is then asked for).
  void add(const std::shared_ptr<Viewer>& viewer);
  void remove(const Viewer* viewer);
  // A viewer lost the chain (its decoder asks for a key frame): a live source is asked for one
  // (at most every 500 ms whoever asks); a recording's viewer is resent the join cache.
  void key_request(const Viewer* viewer);
  // The stream ended: every viewer is told, and later ones are too.
  void end();
  bool ended() const;
  HubStats stats() const;

 private:
  struct Entry {
    std::shared_ptr<Viewer> viewer;
    bool synced = false;  // has every frame since its key frame
  };
  bool send_cache(Entry& e);  // with lock_ held
  void ask_key_frame_locked();

  std::function<void()> ask_key_frame_;
  mutable std::mutex lock_;
  codec::JoinCache cache_;
  std::vector<Entry> viewers_;
  HubStats stats_;
  bool ended_ = false;
  gint64 last_key_ask_us_ = 0;
};

// RTSP: serves the hub at rtsp://ADDRESS:PORT/site. Returns false (with a message) when the
// server cannot listen.
bool start_rtsp(const Options& options, const std::shared_ptr<FrameHub>& hub, std::string& error);
// HTTP and WebSocket: the page at http://ADDRESS:PORT/ and the stream at /stream.
bool start_web(const Options& options, const std::shared_ptr<FrameHub>& hub, std::string& error);

}  // namespace ti::serve
