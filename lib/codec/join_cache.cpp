#include "join_cache.h"

#include "core/error.h"

namespace ti::codec {

JoinCache::JoinCache(const JoinCacheLimits& limits) : limits_(limits) {}

SkelFrameType JoinCache::add(SharedFrame frame) {
  if (!frame)
    throw core::Error("join cache: no frame");
  const SkelFrameHeader header = parse_frame_header(*frame);
  switch (header.type) {
    case SkelFrameType::kConfig:
      config_ = std::move(frame);
      last_was_config_ = true;
      return header.type;
    case SkelFrameType::kKey:
      frames_.clear();
      bytes_ = frame->size();
      key_config_ = last_was_config_ ? config_ : nullptr;
      last_number_ = header.frame_number;
      frames_.push_back(std::move(frame));
      break;
    case SkelFrameType::kDelta:
      if (frames_.empty())
        break;  // no key frame yet, or over the limits: wait for the next
      if (header.frame_number != ((last_number_ + 1) & 0xFFFFu) ||
          frames_.size() + 1 > limits_.max_frames || bytes_ + frame->size() > limits_.max_bytes) {
        clear_frames();
        break;
      }
      bytes_ += frame->size();
      last_number_ = header.frame_number;
      frames_.push_back(std::move(frame));
      break;
  }
  last_was_config_ = false;
  return header.type;
}

std::vector<JoinCache::Typed> JoinCache::joining_typed() const {
  std::vector<Typed> out;
  if (frames_.empty())
    return out;
  out.reserve(frames_.size() + 1);
  if (key_config_)
    out.push_back({key_config_, SkelFrameType::kConfig});
  for (std::size_t i = 0; i < frames_.size(); ++i)
    out.push_back({frames_[i], i == 0 ? SkelFrameType::kKey : SkelFrameType::kDelta});
  return out;
}

std::vector<SharedFrame> JoinCache::joining() const {
  std::vector<SharedFrame> out;
  for (Typed& t : joining_typed())
    out.push_back(std::move(t.frame));
  return out;
}

void JoinCache::clear_frames() {
  frames_.clear();
  key_config_ = nullptr;
  bytes_ = 0;
}

void JoinCache::clear() {
  clear_frames();
  config_ = nullptr;
  last_was_config_ = false;
}

}  // namespace ti::codec
