// The join cache: what a viewer joining a running stream gets.
#include <gtest/gtest.h>

#include "codec/join_cache.h"
#include "core/error.h"

namespace {

using ti::codec::JoinCache;
using ti::codec::SharedFrame;
using ti::codec::SkelFrameType;

SharedFrame frame(SkelFrameType type, std::uint32_t number, std::size_t body = 10) {
  std::vector<std::uint8_t> out;
  ti::codec::begin_frame(out, type, number);
  out.insert(out.end(), body, std::uint8_t(number));
  ti::codec::end_frame(out);
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(out));
}

TEST(JoinCache, HoldsTheConfigTheKeyFrameAndTheDeltasSince) {
  JoinCache cache;
  EXPECT_EQ(cache.add(frame(SkelFrameType::kDelta, 1)), SkelFrameType::kDelta);
  EXPECT_FALSE(cache.ready());  // no key frame yet
  const SharedFrame config = frame(SkelFrameType::kConfig, 2);
  const SharedFrame key = frame(SkelFrameType::kKey, 2);
  EXPECT_EQ(cache.add(config), SkelFrameType::kConfig);
  EXPECT_EQ(cache.add(key), SkelFrameType::kKey);
  const SharedFrame d3 = frame(SkelFrameType::kDelta, 3), d4 = frame(SkelFrameType::kDelta, 4);
  cache.add(d3);
  cache.add(d4);
  ASSERT_TRUE(cache.ready());
  EXPECT_EQ(cache.joining(), (std::vector<SharedFrame>{config, key, d3, d4}));
  EXPECT_EQ(cache.deltas(), 2u);
  EXPECT_EQ(cache.bytes(), key->size() + d3->size() + d4->size());

  // A new key frame without a config before it: the joiner gets no stale config.
  const SharedFrame key5 = frame(SkelFrameType::kKey, 5);
  cache.add(key5);
  EXPECT_EQ(cache.joining(), (std::vector<SharedFrame>{key5}));
}

TEST(JoinCache, AGapOrTheLimitsEmptyItUntilTheNextKeyFrame) {
  JoinCache cache({3, 1 << 20});
  cache.add(frame(SkelFrameType::kKey, 10));
  cache.add(frame(SkelFrameType::kDelta, 12));  // 11 was lost upstream
  EXPECT_FALSE(cache.ready());
  cache.add(frame(SkelFrameType::kDelta, 13));
  EXPECT_FALSE(cache.ready());
  cache.add(frame(SkelFrameType::kKey, 14));
  cache.add(frame(SkelFrameType::kDelta, 15));
  cache.add(frame(SkelFrameType::kDelta, 16));
  EXPECT_EQ(cache.joining().size(), 3u);
  cache.add(frame(SkelFrameType::kDelta, 17));  // a fourth frame: over max_frames
  EXPECT_FALSE(cache.ready());

  JoinCache small({100, 100});
  small.add(frame(SkelFrameType::kKey, 0, 50));
  EXPECT_TRUE(small.ready());
  small.add(frame(SkelFrameType::kDelta, 1, 50));  // over max_bytes
  EXPECT_FALSE(small.ready());
}

TEST(JoinCache, FollowsFrameNumbersAcrossTheSixteenBitWrap) {
  JoinCache cache;
  cache.add(frame(SkelFrameType::kKey, 0x1FFFE));
  cache.add(frame(SkelFrameType::kDelta, 0x1FFFF));
  cache.add(frame(SkelFrameType::kDelta, 0x20000));
  EXPECT_EQ(cache.deltas(), 2u);
}

TEST(JoinCache, RefusesWhatIsNoFrameAndKeepsWhatItHeld) {
  JoinCache cache;
  cache.add(frame(SkelFrameType::kKey, 7));
  auto bad = std::make_shared<std::vector<std::uint8_t>>(*frame(SkelFrameType::kDelta, 8));
  bad->back() ^= 1;  // the CRC
  EXPECT_THROW(cache.add(bad), ti::core::Error);
  EXPECT_THROW(cache.add(nullptr), ti::core::Error);
  EXPECT_EQ(cache.joining().size(), 1u);
  cache.clear();
  EXPECT_FALSE(cache.ready());
}

}  // namespace
