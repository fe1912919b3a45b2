// One coded skeleton stream fanned out to many viewers (ti-serve's RTSP clients and web pages):
// every frame to every viewer, a viewer that joins getting the join cache (join_cache.h) at once,
// a viewer that falls behind sent nothing until it can join again at a key frame, and key frame
// requests answered by the source (a live encoder, at most every 500 ms whoever asks) or by the
// join cache again (a recording). Thread-safety: every member may be called from any thread; the
// viewers' deliver() and end() are called with the hub's lock held.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "join_cache.h"

namespace ti::codec {

// One viewer of the stream.
class StreamViewer {
 public:
  virtual ~StreamViewer() = default;
  // Takes the next frame, with the hub's lock held: it must not block nor call the hub. Returns
  // false when the viewer cannot take it now (it fell behind); the hub then sends it nothing
  // more until the next key frame.
  virtual bool deliver(const SharedFrame& frame, SkelFrameType type) = 0;
  // The stream has ended.
  virtual void end() = 0;
  virtual const char* kind() const = 0;  // what it is, counted apart in the statistics
};

struct FrameHubStats {
  std::uint64_t frames = 0, key_frames = 0, bytes = 0;  // config frames not counted as frames
  std::uint64_t refused = 0;                            // bytes that were no frame
  std::uint64_t joins = 0, resyncs = 0, key_requests = 0, source_key_requests = 0;
  std::vector<std::pair<std::string, int>> viewers;  // per kind(), in order of first join
  int viewers_of(const std::string& kind) const;
};

class FrameHub {
 public:
  // ask_key_frame: asks the source for a key frame (a live encoder); empty for a recording,
  // whose viewers are resent the join cache instead. It is called with the hub's lock held.
  explicit FrameHub(std::function<void()> ask_key_frame,
                    std::chrono::milliseconds key_ask_interval = std::chrono::milliseconds(500),
                    const JoinCacheLimits& limits = {});
  // Replaces the source's key frame request (null: none, as for a recording); once it returns,
  // the old one is not called any more, so a source clears it before it goes.
  void set_key_frame_asker(std::function<void()> ask_key_frame);

  // The source's next frame. Returns false, with the reason, for bytes that are no frame (they
  // are dropped).
  bool publish(SharedFrame frame, std::string* error = nullptr);
  // A viewer joins: it gets the join cache now when there is one, else it waits for the next
  // key frame (which is then asked for). After end() it is told at once.
  void add(const std::shared_ptr<StreamViewer>& viewer);
  void remove(const StreamViewer* viewer);
  // A viewer lost the chain (its decoder asks for a key frame). A live source is asked (at most
  // every key_ask_interval: a request within it is kept and made once the interval is over, at
  // the next frame); a recording's viewer is resent the join cache, at most every
  // key_ask_interval.
  void key_request(const StreamViewer* viewer);
  // The stream ended: every viewer is told, and later ones are too.
  void end();
  bool ended() const;
  FrameHubStats stats() const;
  int viewers() const;

 private:
  struct Entry {
    std::shared_ptr<StreamViewer> viewer;
    bool synced = false;  // has every frame since its key frame
    std::chrono::steady_clock::time_point last_resend{};
  };
  void fell_behind(Entry& e);
  bool send_cache(Entry& e);
  void ask_key_frame_locked();

  std::function<void()> ask_key_frame_;
  std::chrono::milliseconds key_ask_interval_;
  mutable std::mutex lock_;
  JoinCache cache_;
  std::vector<Entry> viewers_;
  FrameHubStats stats_;
  bool ended_ = false;
  bool asked_ = false;
  bool ask_pending_ = false;  // a request within the interval, made when it is over
  std::chrono::steady_clock::time_point last_ask_;
};

}  // namespace ti::codec
