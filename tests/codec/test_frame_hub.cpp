// The frame hub: one stream to many viewers, joining from the join cache.
#include <gtest/gtest.h>

#include <thread>

#include "codec/frame_hub.h"

namespace {

using namespace std::chrono_literals;
using ti::codec::FrameHub;
using ti::codec::SharedFrame;
using ti::codec::SkelFrameType;

SharedFrame frame(SkelFrameType type, std::uint32_t number) {
  std::vector<std::uint8_t> out;
  ti::codec::begin_frame(out, type, number);
  out.insert(out.end(), 8, std::uint8_t(number));
  ti::codec::end_frame(out);
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(out));
}

// Records the frame numbers it gets; refuses frames while `full`.
class Recorder : public ti::codec::StreamViewer {
 public:
  bool deliver(const SharedFrame& f, SkelFrameType type) override {
    if (full)
      return false;
    got.push_back({ti::codec::parse_frame_header(*f).frame_number, type});
    return true;
  }
  void end() override { ended = true; }
  const char* kind() const override { return "test"; }
  std::vector<std::pair<std::uint32_t, SkelFrameType>> got;
  bool full = false, ended = false;
  std::vector<std::uint32_t> numbers() const {
    std::vector<std::uint32_t> n;
    for (const auto& g : got)
      n.push_back(g.first);
    return n;
  }
};

TEST(FrameHub, AViewerJoinsFromTheCacheAndThenGetsEveryFrame) {
  int asked = 0;
  FrameHub hub([&] { ++asked; });
  hub.publish(frame(SkelFrameType::kConfig, 0));
  hub.publish(frame(SkelFrameType::kKey, 0));
  hub.publish(frame(SkelFrameType::kDelta, 1));
  auto v = std::make_shared<Recorder>();
  hub.add(v);
  EXPECT_EQ(v->numbers(), (std::vector<std::uint32_t>{0, 0, 1}));  // config, key, delta
  hub.publish(frame(SkelFrameType::kDelta, 2));
  EXPECT_EQ(v->numbers().back(), 2u);
  EXPECT_EQ(asked, 0);  // it needed no key frame
  const auto s = hub.stats();
  EXPECT_EQ(s.frames, 3u);
  EXPECT_EQ(s.key_frames, 1u);
  EXPECT_EQ(s.joins, 1u);
  EXPECT_EQ(s.viewers_of("test"), 1);
  hub.remove(v.get());
  EXPECT_EQ(hub.viewers(), 0);
}

TEST(FrameHub, BeforeAnyKeyFrameAViewerWaitsAndTheSourceIsAsked) {
  int asked = 0;
  FrameHub hub([&] { ++asked; });
  hub.publish(frame(SkelFrameType::kDelta, 5));  // joined upstream mid-stream: no key frame yet
  auto v = std::make_shared<Recorder>();
  hub.add(v);
  EXPECT_EQ(asked, 1);
  hub.publish(frame(SkelFrameType::kDelta, 6));
  EXPECT_TRUE(v->got.empty());
  hub.publish(frame(SkelFrameType::kKey, 7));
  hub.publish(frame(SkelFrameType::kDelta, 8));
  EXPECT_EQ(v->numbers(), (std::vector<std::uint32_t>{7, 8}));
}

TEST(FrameHub, AViewerThatFallsBehindRejoinsAtTheNextKeyFrame) {
  FrameHub hub(nullptr);
  auto v = std::make_shared<Recorder>();
  hub.publish(frame(SkelFrameType::kKey, 0));
  hub.add(v);
  v->full = true;
  hub.publish(frame(SkelFrameType::kDelta, 1));  // refused: it fell behind
  v->full = false;
  hub.publish(frame(SkelFrameType::kDelta, 2));  // not sent: 1 is missing
  hub.publish(frame(SkelFrameType::kKey, 3));
  hub.publish(frame(SkelFrameType::kDelta, 4));
  EXPECT_EQ(v->numbers(), (std::vector<std::uint32_t>{0, 3, 4}));
  EXPECT_EQ(hub.stats().resyncs, 1u);
}

TEST(FrameHub, KeyRequestsAskALiveSourceAtMostEveryIntervalAndResendARecordingsCache) {
  int asked = 0;
  FrameHub live([&] { ++asked; }, 50ms);
  auto v = std::make_shared<Recorder>();
  live.publish(frame(SkelFrameType::kKey, 0));
  live.add(v);
  live.key_request(v.get());
  live.key_request(v.get());  // within the interval: not asked again
  EXPECT_EQ(asked, 1);
  std::this_thread::sleep_for(60ms);
  live.key_request(v.get());
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(live.stats().key_requests, 3u);

  FrameHub recording(nullptr);
  auto w = std::make_shared<Recorder>();
  recording.publish(frame(SkelFrameType::kKey, 10));
  recording.publish(frame(SkelFrameType::kDelta, 11));
  recording.add(w);
  recording.publish(frame(SkelFrameType::kDelta, 12));
  recording.key_request(w.get());
  EXPECT_EQ(w->numbers(), (std::vector<std::uint32_t>{10, 11, 12, 10, 11, 12}));
  recording.key_request(w.get());  // again at once: not resent within the interval
  EXPECT_EQ(w->got.size(), 6u);
}

TEST(FrameHub, ALiveSourceIsAskedWhenAViewerFallsBehindAndARequestWithinTheIntervalIsKept) {
  int asked = 0;
  FrameHub hub([&] { ++asked; }, 50ms);
  auto v = std::make_shared<Recorder>();
  hub.publish(frame(SkelFrameType::kKey, 0));
  hub.add(v);
  v->full = true;
  hub.publish(frame(SkelFrameType::kDelta, 1));  // it falls behind: a key frame is asked for
  EXPECT_EQ(asked, 1);
  v->full = false;
  hub.key_request(v.get());  // within the interval: kept
  EXPECT_EQ(asked, 1);
  std::this_thread::sleep_for(60ms);
  hub.publish(frame(SkelFrameType::kDelta, 2));  // the kept request is made now
  EXPECT_EQ(asked, 2);
  hub.publish(frame(SkelFrameType::kKey, 3));
  EXPECT_EQ(v->numbers(), (std::vector<std::uint32_t>{0, 3}));
  hub.set_key_frame_asker(nullptr);  // the source goes: never called again
  hub.key_request(v.get());
  EXPECT_EQ(asked, 2);
}

TEST(FrameHub, TheEndReachesEveryViewerAndLaterOnesAndBadBytesAreRefused) {
  FrameHub hub(nullptr);
  auto v = std::make_shared<Recorder>();
  hub.add(v);
  std::string error;
  EXPECT_FALSE(hub.publish(std::make_shared<const std::vector<std::uint8_t>>(5, 0), &error));
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(hub.stats().refused, 1u);
  hub.end();
  EXPECT_TRUE(v->ended);
  hub.publish(frame(SkelFrameType::kKey, 0));  // after the end: nothing more
  EXPECT_TRUE(v->got.empty());
  auto late = std::make_shared<Recorder>();
  hub.add(late);
  EXPECT_TRUE(late->ended);
  EXPECT_TRUE(hub.ended());
}

}  // namespace
