// What a viewer that joins a running skeleton stream needs before the next frame: the last
// config frame, the last key frame and every delta frame since, so that it decodes at once
// instead of waiting for the next key frame (a "GOP cache", as streaming servers keep one).
// Frames are shared, not copied. Thread-safety: none; one owner (a server holds it under its
// lock).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "skel_bitstream.h"

namespace ti::codec {

using SharedFrame = std::shared_ptr<const std::vector<std::uint8_t>>;

struct JoinCacheLimits {
  std::size_t max_frames = 900;  // key frame included: 60 s at 15 frames/s
  std::size_t max_bytes = std::size_t{64} << 20;
};

class JoinCache {
 public:
  explicit JoinCache(const JoinCacheLimits& limits = {});

  // Takes the stream's next frame and returns its type. Throws core::Error for bytes that are
  // not a frame of the bitstream (the cache is then unchanged). A delta frame that does not
  // follow the last one (a frame lost upstream), or that makes the frames since the key frame
  // exceed the limits, empties the cache until the next key frame.
  SkelFrameType add(SharedFrame frame);

  // Whether a viewer can join now: a key frame and every frame since are held.
  bool ready() const { return !frames_.empty(); }
  // The frames a joining viewer gets, in order: the config frame before the key frame (when
  // the stream sent one), the key frame and the delta frames since. Empty when not ready().
  std::vector<SharedFrame> joining() const;
  // The same with each frame's type.
  struct Typed {
    SharedFrame frame;
    SkelFrameType type;
  };
  std::vector<Typed> joining_typed() const;
  // The delta frames held after the key frame.
  std::size_t deltas() const { return frames_.empty() ? 0 : frames_.size() - 1; }
  std::size_t bytes() const { return bytes_; }
  // Forgets everything (a new stream).
  void clear();

 private:
  void clear_frames();

  JoinCacheLimits limits_;
  SharedFrame config_;               // the last config frame seen
  SharedFrame key_config_;           // the config frame that came just before the key frame
  std::vector<SharedFrame> frames_;  // key frame first
  std::size_t bytes_ = 0;
  bool last_was_config_ = false;
  std::uint32_t last_number_ = 0;  // of the last key or delta frame held
};

}  // namespace ti::codec
