#include "gst/input_matching.h"

#include <utility>

#include "capture/frame_matching.h"

namespace ti::gst {

namespace {

capture::TimedFrame timed(const TimedFrame& f) {
  return {f.running_time, f.duration};
}

}  // namespace

std::optional<TimedFrame> SlottedInput::peek() const {
  return peek_timed(pad_, period_, verb_);
}

InputChoice SlottedInput::first() {
  InputChoice c;
  if (slot_)
    c.where = Chosen::kSlot;
  else if ((c.head = peek()))
    c.where = Chosen::kHead;
  return c;
}

InputChoice SlottedInput::match(GstClockTime reference, GstClockTime tolerance,
                                bool more_may_come) {
  using capture::MatchStep;
  InputChoice c;
  // Each step drops a frame or decides; frame times only grow, so each frame is seen once.
  for (;;) {
    std::optional<TimedFrame> head = peek();
    if (slot_) {
      std::optional<capture::TimedFrame> next;
      if (head)
        next = timed(*head);
      switch (capture::choose_step(reference, tolerance, timed(*slot_), next, more_may_come)) {
        case MatchStep::kDropHeld:
          GST_LOG_OBJECT(pad_, "dropping the frame at %" GST_TIME_FORMAT,
                         GST_TIME_ARGS(slot_->running_time));
          slot_.reset();
          continue;
        case MatchStep::kMatch:
          c.where = Chosen::kSlot;
          return c;
        case MatchStep::kWait:
          c.wait = true;
          return c;
        case MatchStep::kTakeNext:
        case MatchStep::kNoMatch:
          return c;
      }
      continue;
    }
    if (!head) {
      c.wait = more_may_come;
      return c;
    }
    switch (capture::choose_step(reference, tolerance, timed(*head), std::nullopt, more_may_come)) {
      case MatchStep::kDropHeld:
        GST_LOG_OBJECT(pad_, "dropping the frame at %" GST_TIME_FORMAT,
                       GST_TIME_ARGS(head->running_time));
        gst_aggregator_pad_drop_buffer(pad_);
        break;
      case MatchStep::kMatch:
        c.where = Chosen::kHead;
        c.head = std::move(head);
        return c;
      case MatchStep::kWait:
        // Earlier than the reference frame: the input's next frame may be nearer. Look at it.
        slot_ = std::move(head);
        gst_aggregator_pad_drop_buffer(pad_);
        break;
      case MatchStep::kTakeNext:
      case MatchStep::kNoMatch:
        return c;
    }
  }
}

const TimedFrame& SlottedInput::frame(const InputChoice& choice) const {
  return choice.where == Chosen::kSlot ? *slot_ : *choice.head;
}

void SlottedInput::consume(const InputChoice& choice) {
  if (choice.where == Chosen::kSlot)
    slot_.reset();
  else if (choice.where == Chosen::kHead)
    gst_aggregator_pad_drop_buffer(pad_);
}

void SlottedInput::park(InputChoice& choice) {
  if (choice.where != Chosen::kHead)
    return;
  slot_ = std::move(choice.head);
  choice.head.reset();
  choice.where = Chosen::kSlot;
  gst_aggregator_pad_drop_buffer(pad_);
}

}  // namespace ti::gst
