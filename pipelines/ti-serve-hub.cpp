// The hub of ti-serve (ti-serve.h): every frame to every viewer, joining from the join cache.
#include <algorithm>
#include <exception>

#include "ti-serve.h"

GST_DEBUG_CATEGORY_STATIC(ti_serve_debug);
#define GST_CAT_DEFAULT ti_serve_debug

namespace ti::serve {

namespace {
constexpr gint64 kKeyAskIntervalUs = 500000;
}

FrameHub::FrameHub(std::function<void()> ask_key_frame) : ask_key_frame_(std::move(ask_key_frame)) {
  GST_DEBUG_CATEGORY_INIT(ti_serve_debug, "ti-serve", 0, "ti-serve");
}

void FrameHub::ask_key_frame_locked() {
  if (!ask_key_frame_)
    return;
  const gint64 now = g_get_monotonic_time();
  if (last_key_ask_us_ != 0 && now - last_key_ask_us_ < kKeyAskIntervalUs)
    return;
  last_key_ask_us_ = now;
  stats_.encoder_key_requests++;
  ask_key_frame_();
}

bool FrameHub::send_cache(Entry& e) {
  for (const codec::SharedFrame& f : cache_.joining()) {
    const auto type = codec::parse_frame_header(*f).type;
    if (!e.viewer->deliver(f, type))
      return e.synced = false;
  }
  return e.synced = true;
}

void FrameHub::publish(codec::SharedFrame frame) {
  std::lock_guard<std::mutex> g(lock_);
  codec::SkelFrameType type;
  try {
    type = cache_.add(frame);
  } catch (const std::exception& ex) {
    GST_WARNING("dropping what the source gave: %s", ex.what());
    return;
  }
  if (type != codec::SkelFrameType::kConfig) {
    stats_.frames++;
    stats_.key_frames += type == codec::SkelFrameType::kKey;
  }
  stats_.bytes += frame->size();
  for (Entry& e : viewers_) {
    if (!e.synced) {
      // A viewer that waits joins at a key frame (the config before it, too).
      if (type == codec::SkelFrameType::kDelta)
        continue;
      if (type == codec::SkelFrameType::kKey)
        stats_.resyncs++;
    }
    const bool ok = e.viewer->deliver(frame, type);
    if (type == codec::SkelFrameType::kKey)
      e.synced = ok;
    else if (type == codec::SkelFrameType::kDelta && !ok)
      e.synced = false;
  }
}

void FrameHub::add(const std::shared_ptr<Viewer>& viewer) {
  std::lock_guard<std::mutex> g(lock_);
  if (ended_) {
    viewer->end();
    return;
  }
  stats_.joins++;
  viewers_.push_back({viewer, false});
  Entry& e = viewers_.back();
  if (!cache_.ready() || !send_cache(e))
    ask_key_frame_locked();
  GST_INFO("a %s viewer joins (%s)", viewer->kind(), e.synced ? "from the join cache" : "waits");
}

void FrameHub::remove(const Viewer* viewer) {
  std::lock_guard<std::mutex> g(lock_);
  std::erase_if(viewers_, [&](const Entry& e) { return e.viewer.get() == viewer; });
}

void FrameHub::key_request(const Viewer* viewer) {
  std::lock_guard<std::mutex> g(lock_);
  stats_.key_requests++;
  if (ask_key_frame_) {
    ask_key_frame_locked();
    return;
  }
  for (Entry& e : viewers_)
    if (e.viewer.get() == viewer && cache_.ready()) {
      stats_.resyncs++;
      send_cache(e);
    }
}

void FrameHub::end() {
  std::lock_guard<std::mutex> g(lock_);
  ended_ = true;
  for (Entry& e : viewers_)
    e.viewer->end();
}

bool FrameHub::ended() const {
  std::lock_guard<std::mutex> g(lock_);
  return ended_;
}

HubStats FrameHub::stats() const {
  std::lock_guard<std::mutex> g(lock_);
  HubStats s = stats_;
  for (const Entry& e : viewers_)
    (std::string(e.viewer->kind()) == "rtsp" ? s.rtsp_viewers : s.web_viewers)++;
  return s;
}

}  // namespace ti::serve
