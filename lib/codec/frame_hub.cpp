#include "frame_hub.h"

#include <algorithm>
#include <exception>

namespace ti::codec {

int FrameHubStats::viewers_of(const std::string& kind) const {
  for (const auto& [k, n] : viewers)
    if (k == kind)
      return n;
  return 0;
}

FrameHub::FrameHub(std::function<void()> ask_key_frame, std::chrono::milliseconds key_ask_interval,
                   const JoinCacheLimits& limits)
    : ask_key_frame_(std::move(ask_key_frame)),
      key_ask_interval_(key_ask_interval),
      cache_(limits) {}

void FrameHub::set_key_frame_asker(std::function<void()> ask_key_frame) {
  const std::lock_guard<std::mutex> g(lock_);
  ask_key_frame_ = std::move(ask_key_frame);
}

void FrameHub::ask_key_frame_locked() {
  if (!ask_key_frame_)
    return;
  const auto now = std::chrono::steady_clock::now();
  if (asked_ && now - last_ask_ < key_ask_interval_) {
    ask_pending_ = true;
    return;
  }
  ask_pending_ = false;
  asked_ = true;
  last_ask_ = now;
  stats_.source_key_requests++;
  ask_key_frame_();
}

bool FrameHub::send_cache(Entry& e) {
  for (const JoinCache::Typed& f : cache_.joining_typed())
    if (!e.viewer->deliver(f.frame, f.type)) {
      fell_behind(e);
      return false;
    }
  return e.synced = true;
}

// A viewer that could not take a frame waits for a key frame: ask for one.
void FrameHub::fell_behind(Entry& e) {
  if (!e.synced)
    return;
  e.synced = false;
  ask_key_frame_locked();
}

bool FrameHub::publish(SharedFrame frame, std::string* error) {
  const std::lock_guard<std::mutex> g(lock_);
  if (ended_)
    return true;
  SkelFrameType type;
  try {
    type = cache_.add(frame);
  } catch (const std::exception& ex) {
    stats_.refused++;
    if (error)
      *error = ex.what();
    return false;
  }
  if (type != SkelFrameType::kConfig) {
    stats_.frames++;
    stats_.key_frames += type == SkelFrameType::kKey;
  }
  stats_.bytes += frame->size();
  if (type == SkelFrameType::kKey)
    ask_pending_ = false;  // answered
  else if (ask_pending_)
    ask_key_frame_locked();
  for (Entry& e : viewers_) {
    // A viewer that waits joins at a key frame (and takes the config frame before it).
    if (!e.synced && type == SkelFrameType::kDelta)
      continue;
    if (!e.synced && type == SkelFrameType::kKey)
      stats_.resyncs++;
    const bool ok = e.viewer->deliver(frame, type);
    if (type == SkelFrameType::kKey && ok)
      e.synced = true;
    else if (!ok)
      fell_behind(e);
  }
  return true;
}

void FrameHub::add(const std::shared_ptr<StreamViewer>& viewer) {
  const std::lock_guard<std::mutex> g(lock_);
  if (ended_) {
    viewer->end();
    return;
  }
  stats_.joins++;
  viewers_.push_back({viewer, false, {}});
  if (!cache_.ready())
    ask_key_frame_locked();
  else
    send_cache(viewers_.back());
}

void FrameHub::remove(const StreamViewer* viewer) {
  const std::lock_guard<std::mutex> g(lock_);
  std::erase_if(viewers_, [&](const Entry& e) { return e.viewer.get() == viewer; });
}

void FrameHub::key_request(const StreamViewer* viewer) {
  const std::lock_guard<std::mutex> g(lock_);
  if (ended_)
    return;
  stats_.key_requests++;
  if (ask_key_frame_) {
    ask_key_frame_locked();
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  for (Entry& e : viewers_)
    if (e.viewer.get() == viewer && cache_.ready() &&
        (e.last_resend == std::chrono::steady_clock::time_point{} ||
         now - e.last_resend >= key_ask_interval_)) {
      e.last_resend = now;
      stats_.resyncs++;
      e.synced = false;
      send_cache(e);
    }
}

void FrameHub::end() {
  const std::lock_guard<std::mutex> g(lock_);
  if (ended_)
    return;
  ended_ = true;
  for (Entry& e : viewers_)
    e.viewer->end();
}

bool FrameHub::ended() const {
  const std::lock_guard<std::mutex> g(lock_);
  return ended_;
}

int FrameHub::viewers() const {
  const std::lock_guard<std::mutex> g(lock_);
  return int(viewers_.size());
}

FrameHubStats FrameHub::stats() const {
  const std::lock_guard<std::mutex> g(lock_);
  FrameHubStats s = stats_;
  for (const Entry& e : viewers_) {
    const std::string kind = e.viewer->kind();
    auto it = std::find_if(s.viewers.begin(), s.viewers.end(),
                           [&](const auto& p) { return p.first == kind; });
    if (it == s.viewers.end())
      s.viewers.emplace_back(kind, 1);
    else
      it->second++;
  }
  return s;
}

}  // namespace ti::codec
