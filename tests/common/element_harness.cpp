#include "common/element_harness.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>
#include <thread>

namespace ti::test {

std::string message_text(GstMessage* m) {
  GError* e = nullptr;
  if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR)
    gst_message_parse_error(m, &e, nullptr);
  else if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING)
    gst_message_parse_warning(m, &e, nullptr);
  if (!e) {
    ADD_FAILURE() << "not an error or warning: " << GST_MESSAGE_TYPE_NAME(m);
    return {};
  }
  std::string text = e->message;
  g_error_free(e);
  return text;
}

BusReader::BusReader(GstBus* bus) : bus_(bus) {}

std::string BusReader::error(GstClockTime timeout) {
  GstMessage* m = gst_bus_timed_pop_filtered(bus_.get(), timeout, GST_MESSAGE_ERROR);
  if (!m)
    return {};
  std::string text = message_text(m);
  gst_message_unref(m);
  return text;
}

std::vector<std::string> BusReader::texts(GstMessageType type) {
  std::vector<std::string> v;
  while (GstMessage* m = gst_bus_pop_filtered(bus_.get(), type)) {
    v.push_back(message_text(m));
    gst_message_unref(m);
  }
  return v;
}

std::vector<std::string> BusReader::errors() {
  return texts(GST_MESSAGE_ERROR);
}

std::vector<std::string> BusReader::warnings() {
  return texts(GST_MESSAGE_WARNING);
}

Structure BusReader::element_message(GstClockTime timeout) {
  GstMessage* m = gst_bus_timed_pop_filtered(bus_.get(), timeout, GST_MESSAGE_ELEMENT);
  if (!m)
    return nullptr;
  Structure s(gst_structure_copy(gst_message_get_structure(m)));
  gst_message_unref(m);
  return s;
}

std::vector<Structure> BusReader::element_messages(const char* name) {
  std::vector<Structure> v;
  while (GstMessage* m = gst_bus_pop_filtered(bus_.get(), GST_MESSAGE_ELEMENT)) {
    const GstStructure* s = gst_message_get_structure(m);
    if (s && gst_structure_has_name(s, name))
      v.emplace_back(gst_structure_copy(s));
    gst_message_unref(m);
  }
  return v;
}

ElementBus::ElementBus(GstElement* element)
    : BusReader(gst_bus_new()), element_(GST_ELEMENT(gst_object_ref(element))) {
  gst_element_set_bus(element_, bus());
}

ElementBus::~ElementBus() {
  gst_element_set_bus(element_, nullptr);
  gst_object_unref(element_);
}

guint64 stat_uint(GstElement* element, const char* field) {
  GstStructure* s = nullptr;
  g_object_get(element, "stats", &s, nullptr);
  guint64 v = G_MAXUINT64;
  EXPECT_TRUE(s && gst_structure_get_uint64(s, field, &v)) << field;
  if (s)
    gst_structure_free(s);
  return v;
}

double stat_double(GstElement* element, const char* field) {
  GstStructure* s = nullptr;
  g_object_get(element, "stats", &s, nullptr);
  double v = std::nan("");
  EXPECT_TRUE(s && gst_structure_get_double(s, field, &v)) << field;
  if (s)
    gst_structure_free(s);
  return v;
}

bool wait_stat(GstElement* element, const char* field, guint64 value) {
  for (int i = 0; i < 1000; ++i) {
    if (stat_uint(element, field) == value)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

Harness::Harness(const std::string& element, const std::string& properties)
    : h_(element.find(' ') != std::string::npos ? gst_harness_new_parse(element.c_str())
                                                : gst_harness_new(element.c_str())),
      bus_(std::make_unique<ElementBus>(h_->element)) {
  set(properties);
}

Harness::Harness(GstElement* element, const char* sink_pad, const char* src_pad)
    : h_(gst_harness_new_with_element(element, sink_pad, src_pad)) {}

Harness::~Harness() {
  gst_harness_teardown(h_);
}

void Harness::set(const std::string& properties) {
  std::istringstream in(properties);
  std::string item;
  while (in >> item) {
    const std::size_t eq = item.find('=');
    gst_util_set_object_arg(G_OBJECT(h_->element), item.substr(0, eq).c_str(),
                            item.substr(eq + 1).c_str());
  }
}

void Harness::set_src_caps(const std::string& caps) {
  gst_harness_set_src_caps_str(h_, caps.c_str());
}

void Harness::set_src_caps(GstCaps* caps) {
  gst_harness_set_src_caps(h_, caps);
}

void Harness::play() {
  gst_harness_play(h_);
}

GstFlowReturn Harness::push(GstBuffer* buffer) {
  return gst_harness_push(h_, buffer);
}

GstBuffer* Harness::pull() {
  return gst_harness_pull(h_);
}

GstBuffer* Harness::try_pull() {
  return gst_harness_try_pull(h_);
}

bool Harness::push_event(GstEvent* event) {
  return gst_harness_push_event(h_, event);
}

GstCaps* Harness::output_caps() {
  return gst_pad_get_current_caps(h_->sinkpad);
}

BusReader& Harness::bus() {
  if (!bus_) {
    ADD_FAILURE() << "a harness on pads reads its messages from its element's ElementBus";
    bus_ = std::make_unique<ElementBus>(h_->element);
  }
  return *bus_;
}

Pipeline::Pipeline(const std::string& description) {
  GError* err = nullptr;
  GstElement* p = gst_parse_launch(description.c_str(), &err);
  if (err) {
    ADD_FAILURE() << "cannot parse '" << description << "': " << err->message;
    g_error_free(err);
    if (p)
      gst_object_unref(p);
    return;
  }
  pipeline_ = p;
  bus_ = std::make_unique<BusReader>(gst_element_get_bus(pipeline_));
}

Pipeline::~Pipeline() {
  if (!pipeline_)
    return;
  gst_element_set_state(pipeline_, GST_STATE_NULL);
  named_.clear();
  bus_.reset();
  gst_object_unref(pipeline_);
}

GstElement* Pipeline::element(const std::string& name) {
  if (const auto found = named_.find(name); found != named_.end())
    return found->second.get();
  GstElement* e = pipeline_ ? gst_bin_get_by_name(GST_BIN(pipeline_), name.c_str()) : nullptr;
  if (!e) {
    ADD_FAILURE() << "no element called " << name;
    return nullptr;
  }
  named_.emplace(name, e);
  return e;
}

GstStateChangeReturn Pipeline::set_state(GstState state) {
  return gst_element_set_state(pipeline_, state);
}

GstSample* Pipeline::pull_sample(const std::string& name, GstClockTime timeout) {
  GstElement* sink = element(name);
  return sink ? gst_app_sink_try_pull_sample(GST_APP_SINK(sink), timeout) : nullptr;
}

GstFlowReturn Pipeline::push(const std::string& name, GstBuffer* buffer) {
  GstElement* src = element(name);
  if (!src) {
    gst_buffer_unref(buffer);
    return GST_FLOW_ERROR;
  }
  return gst_app_src_push_buffer(GST_APP_SRC(src), buffer);
}

void Pipeline::end_of_stream(const std::string& name) {
  if (GstElement* src = element(name))
    gst_app_src_end_of_stream(GST_APP_SRC(src));
}

Pipeline::Run Pipeline::run_until_eos(GstClockTime bound) {
  Run run;
  const GstClockTime deadline = gst_util_get_timestamp() + bound;
  for (;;) {
    const GstClockTime now = gst_util_get_timestamp();
    GstMessage* m = gst_bus_timed_pop_filtered(
        bus_->bus(), now < deadline ? deadline - now : 0,
        GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_ELEMENT));
    if (!m)
      return run;
    const GstMessageType type = GST_MESSAGE_TYPE(m);
    if (type == GST_MESSAGE_EOS)
      run.eos = true;
    else if (type == GST_MESSAGE_ERROR)
      run.error = message_text(m);
    else
      run.element_messages.emplace_back(gst_structure_copy(gst_message_get_structure(m)));
    gst_message_unref(m);
    if (type != GST_MESSAGE_ELEMENT)
      return run;
  }
}

std::string pipeline_error(const std::string& description) {
  Pipeline p(description);
  if (!p)
    return "(launch failed)";
  // Errors from negotiation are posted by the streaming thread, after the state change may
  // already have returned: wait for the message itself.
  p.set_state(GST_STATE_PAUSED);
  return p.error(30 * GST_SECOND);
}

}  // namespace ti::test
