// What an element test drives, owned: a GstHarness around one element or a launch line
// (`Harness`), harnesses on the pads of an element with several (`Harness` on pads, with an
// `ElementBus` the owner of the element sets), and a parsed pipeline (`Pipeline`). Each reads its
// element's messages from a bus of its own; destructors stop, tear down and unref, so a test that
// fails half-way leaves neither a streaming thread nor a reference behind.
//
// Reading the bus takes messages off it: a read for one type drops the messages of other types
// that came before (as gst_bus_pop_filtered does), so the order of the reads matters.
#pragma once

#include <gst/check/gstharness.h>
#include <gst/gst.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ti::test {

struct ObjectUnref {
  void operator()(gpointer object) const { gst_object_unref(object); }
};
struct StructureFree {
  void operator()(GstStructure* s) const { gst_structure_free(s); }
};
// A GstObject reference and a GstStructure, released when they go out of scope.
template <class T>
using ObjectPtr = std::unique_ptr<T, ObjectUnref>;
using Structure = std::unique_ptr<GstStructure, StructureFree>;

// The text of an error or warning message (the message stays the caller's).
std::string message_text(GstMessage* m);

// The messages of one bus, taken off it as the test asks for them.
class BusReader {
 public:
  explicit BusReader(GstBus* bus);  // takes the reference
  GstBus* bus() const { return bus_.get(); }
  // The text of the first error on the bus, waiting up to `timeout` for it ("" when none comes).
  std::string error(GstClockTime timeout = 0);
  // The texts of the errors, of the warnings now on the bus.
  std::vector<std::string> errors();
  std::vector<std::string> warnings();
  // The first element message now on the bus or within `timeout` (any name; null when none).
  Structure element_message(GstClockTime timeout = 0);
  // Every element message now on the bus called `name` (the others are dropped).
  std::vector<Structure> element_messages(const char* name);

 private:
  std::vector<std::string> texts(GstMessageType type);
  ObjectPtr<GstBus> bus_;
};

// A bus of our own set on an element (not in a pipeline) to read what it posts; removed again when
// this goes (it keeps a reference to the element until then).
class ElementBus : public BusReader {
 public:
  explicit ElementBus(GstElement* element);
  ~ElementBus();
  ElementBus(const ElementBus&) = delete;
  ElementBus& operator=(const ElementBus&) = delete;

 private:
  GstElement* element_;
};

// The stats structure's field of `element` (G_MAXUINT64 or NaN, and a failure, when absent).
guint64 stat_uint(GstElement* element, const char* field);
double stat_double(GstElement* element, const char* field);
// Waits (up to 10 s) for stat_uint(element, field) to reach `value`.
bool wait_stat(GstElement* element, const char* field, guint64 value);

class Harness {
 public:
  // `element` is a factory name or, with a space, a launch line such as "tiplydec
  // frame-per-buffer=false" or "a ! b" (the harness then holds a bin; properties read at start
  // are set this way). `properties` ("name=value name=value") are set on the element after.
  explicit Harness(const std::string& element, const std::string& properties = "");
  // A harness on pads of `element`, which other harnesses share: its messages are read through
  // an ElementBus that the element's owner holds.
  Harness(GstElement* element, const char* sink_pad, const char* src_pad);
  ~Harness();
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  GstHarness* get() { return h_; }
  GstHarness* operator->() { return h_; }
  GstElement* element() { return h_->element; }

  void set(const std::string& properties);
  void set_src_caps(const std::string& caps);
  void set_src_caps(GstCaps* caps);  // takes the caps
  void play();
  GstFlowReturn push(GstBuffer* buffer);  // takes the buffer
  GstBuffer* pull();                      // waits (the harness's bound); transfer full
  GstBuffer* try_pull();                  // nullptr when nothing is queued
  bool push_event(GstEvent* event);
  // The caps of the buffers out (transfer full).
  GstCaps* output_caps();
  guint64 stat(const char* field) { return stat_uint(element(), field); }

  // The element's messages (a harness made on pads has none of its own: see the constructor).
  BusReader& bus();
  std::string error(GstClockTime timeout = 0) { return bus().error(timeout); }
  std::vector<std::string> warnings() { return bus().warnings(); }
  std::vector<Structure> element_messages(const char* name) { return bus().element_messages(name); }

 private:
  GstHarness* h_;
  std::unique_ptr<ElementBus> bus_;
};

// A pipeline from a gst-launch description (a failure when it does not parse). The destructor sets
// it to NULL and drops it and every element handed out.
class Pipeline {
 public:
  explicit Pipeline(const std::string& description);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  explicit operator bool() const { return pipeline_ != nullptr; }
  GstElement* get() { return pipeline_; }
  // The element called `name` (the pipeline keeps the reference; null and a failure when absent).
  GstElement* element(const std::string& name);

  GstStateChangeReturn set_state(GstState state);
  GstStateChangeReturn play() { return set_state(GST_STATE_PLAYING); }
  // The next sample of appsink `name` (transfer full), null at the end of the stream or when
  // none comes within `timeout`.
  GstSample* pull_sample(const std::string& name, GstClockTime timeout = GST_CLOCK_TIME_NONE);
  // Pushes `buffer` (taken) into appsrc `name`; ends its stream.
  GstFlowReturn push(const std::string& name, GstBuffer* buffer);
  void end_of_stream(const std::string& name);

  // What came to the bus until the end of the stream or the first error, with a bound.
  struct Run {
    bool eos = false;                         // the stream ended
    std::string error;                        // the first error's text
    std::vector<Structure> element_messages;  // on the way, in order
  };
  Run run_until_eos(GstClockTime bound);

  BusReader& bus() { return *bus_; }
  std::string error(GstClockTime timeout = 0) { return bus_->error(timeout); }

 private:
  GstElement* pipeline_ = nullptr;
  std::unique_ptr<BusReader> bus_;
  std::map<std::string, ObjectPtr<GstElement>> named_;
};

// Sets `description` to PAUSED and returns the first error message on its bus ("" when none comes
// within 30 s; "(launch failed)" when it does not parse).
std::string pipeline_error(const std::string& description);

}  // namespace ti::test
