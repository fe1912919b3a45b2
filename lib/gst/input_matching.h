// One input's frames matched against a reference frame's running time, for an aggregator that
// keeps a one-frame slot per input beside the input's queue (ticlustermux). The rule is
// ti::capture::choose_step's; this applies it to the slot and the queue's head, and the element
// keeps only what it does with the outcome.
//
// Frames stay in the queue while they are looked at, so that GstAggregator sees which inputs have
// data. A frame moves to the slot only to look at the frame after it, or (park) while the element
// waits for another input, so that upstream can push on: several inputs may be fed by one thread.
// Thread-safety: call from the aggregator's streaming thread (or while it is stopped).
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <optional>

#include "gst/aggregator_time.h"

namespace ti::gst {

// Where the frame chosen of an input is.
enum class Chosen { kNone, kSlot, kHead };

// What an input has for one reference frame.
struct InputChoice {
  Chosen where = Chosen::kNone;
  std::optional<TimedFrame> head;  // the chosen frame, left at the queue's head (kHead)
  bool wait = false;               // kNone, undecided until the input's next frame arrives
};

class SlottedInput {
 public:
  SlottedInput() = default;
  // `verb` names what the element does with the frames, for peek_timed's errors ("matched").
  SlottedInput(GstAggregatorPad* pad, const char* verb) : pad_(pad), verb_(verb) {}

  GstAggregatorPad* pad() const { return pad_; }
  // Stands in for the duration of a buffer without one (GST_CLOCK_TIME_NONE while unknown).
  void set_frame_period(GstClockTime period) { period_ = period; }
  bool holds_frame() const { return slot_.has_value(); }
  // Forgets the slot's frame (a flush).
  void clear() { slot_.reset(); }

  // The first frame: the slot's, else the queue's head (peek_timed); kNone when there is none.
  InputChoice first();
  // The frame for the reference frame at running time `reference`, within `tolerance`; frames
  // that cannot match it or a later one are dropped on the way. `more_may_come` as for
  // choose_step: false at the input's end or when the element cannot wait any longer.
  InputChoice match(GstClockTime reference, GstClockTime tolerance, bool more_may_come);

  // The chosen frame (`choice.where` is not kNone).
  const TimedFrame& frame(const InputChoice& choice) const;
  // Uses up the chosen frame.
  void consume(const InputChoice& choice);
  // Moves a frame chosen at the queue's head into the slot, freeing the queue (the element waits
  // for another input; the choice then refers to the slot).
  void park(InputChoice& choice);

 private:
  std::optional<TimedFrame> peek() const;

  GstAggregatorPad* pad_ = nullptr;
  const char* verb_ = "matched";
  GstClockTime period_ = GST_CLOCK_TIME_NONE;
  std::optional<TimedFrame> slot_;
};

}  // namespace ti::gst
