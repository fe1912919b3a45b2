// The pads elements are made of (lib/gst): an aggregator pad that owns a C++ state, and the
// snapshot of an element's sink pads as owning references.
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <string>

#include "gst/pad_list.h"
#include "gst/state_pad.h"

namespace {

// Counts its live instances, so that a test sees when the pad deletes it.
struct Counted {
  static constexpr const char* kPadTypeName = "TiTestStatePad";
  static inline int alive = 0;
  Counted() { ++alive; }
  ~Counted() { --alive; }
  Counted(const Counted&) = delete;
  Counted& operator=(const Counted&) = delete;
  int frames = 7;
};

using TestPad = ti::gst::StatePad<Counted>;

GstPad* new_pad(const char* name, GstPadDirection direction) {
  return GST_PAD(g_object_new(TestPad::type(), "name", name, "direction", direction, nullptr));
}

}  // namespace

TEST(StatePad, AnAggregatorPadThatOwnsItsState) {
  EXPECT_STREQ(g_type_name(TestPad::type()), "TiTestStatePad");
  EXPECT_EQ(g_type_parent(TestPad::type()), GST_TYPE_AGGREGATOR_PAD);
  ASSERT_EQ(Counted::alive, 0);
  GstPad* pad = GST_PAD(gst_object_ref_sink(new_pad("sink_0", GST_PAD_SINK)));
  EXPECT_EQ(Counted::alive, 1);
  TestPad* p = TestPad::of(pad);
  EXPECT_EQ(static_cast<gpointer>(p), static_cast<gpointer>(pad));
  EXPECT_EQ(static_cast<gpointer>(p->agg()), static_cast<gpointer>(pad));
  EXPECT_EQ(p->state().frames, 7);
  p->state().frames = 8;
  EXPECT_EQ(TestPad::of(pad)->state().frames, 8);
  gst_object_unref(pad);
  EXPECT_EQ(Counted::alive, 0);
}

TEST(SinkPads, ASnapshotInOrderThatKeepsReleasedPadsValid) {
  GstElement* element = gst_bin_new("element");
  for (const char* name : {"sink_0", "sink_1"})
    ASSERT_TRUE(gst_element_add_pad(element, new_pad(name, GST_PAD_SINK)));
  ASSERT_TRUE(gst_element_add_pad(element, new_pad("src", GST_PAD_SRC)));
  {
    const std::vector<ti::gst::PadRef<TestPad>> pads = ti::gst::sink_pads<TestPad>(element);
    ASSERT_EQ(pads.size(), 2u);
    std::vector<std::string> names;
    for (const auto& p : pads)
      names.push_back(GST_OBJECT_NAME(p.get()));
    EXPECT_EQ(names, (std::vector<std::string>{"sink_0", "sink_1"}));
    // Released while the snapshot holds it: the pad and its state stay.
    ASSERT_TRUE(gst_element_remove_pad(element, GST_PAD(pads[0].get())));
    EXPECT_EQ(Counted::alive, 3);
    EXPECT_EQ(pads[0]->state().frames, 7);
    const ti::gst::PadRef<TestPad> copy = pads[0];
    EXPECT_EQ(copy.get(), pads[0].get());
    EXPECT_EQ(ti::gst::sink_pads<TestPad>(element).size(), 1u);
  }
  EXPECT_EQ(Counted::alive, 2);  // the released pad went with the last reference
  gst_object_unref(element);
  EXPECT_EQ(Counted::alive, 0);
}
