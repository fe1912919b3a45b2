// The helpers elements are made of (lib/gst): the structure builder, the buffer views, the
// running time of a buffer and the output segment an aggregator follows.
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "gst/aggregator_time.h"
#include "gst/buffer_views.h"
#include "gst/structure_builder.h"
#include "test_aggregator.h"

namespace {

std::string error_of(auto f) {
  try {
    f();
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "(accepted)";
}

GstBuffer* buffer_of(std::initializer_list<gsize> sizes) {
  GstBuffer* b = gst_buffer_new();
  for (const gsize n : sizes)
    gst_buffer_append_memory(b, gst_allocator_alloc(nullptr, n, nullptr));
  return b;
}

}  // namespace

TEST(StructureBuilder, EachFieldHasTheTypeOfItsValue) {
  GstStructure* s = ti::gst::StructureBuilder("stats")
                        .set("frames", guint64(7))
                        .set("views", guint(3))
                        .set("level", 25)
                        .set("mean-ms", 1.5)
                        .set("learning", true)
                        .set("state", std::string("tracking"))
                        .take();
  EXPECT_EQ(gst_structure_get_field_type(s, "frames"), G_TYPE_UINT64);
  EXPECT_EQ(gst_structure_get_field_type(s, "views"), G_TYPE_UINT);
  EXPECT_EQ(gst_structure_get_field_type(s, "level"), G_TYPE_INT);
  EXPECT_EQ(gst_structure_get_field_type(s, "mean-ms"), G_TYPE_DOUBLE);
  EXPECT_EQ(gst_structure_get_field_type(s, "learning"), G_TYPE_BOOLEAN);
  EXPECT_STREQ(gst_structure_get_string(s, "state"), "tracking");
  ti::gst::Fields(s).set("late", guint64(2));
  guint64 late = 0;
  EXPECT_TRUE(gst_structure_get_uint64(s, "late", &late));
  EXPECT_EQ(late, 2u);
  gst_structure_free(s);
}

TEST(BufferViews, RgbdLayoutIsCheckedOnceWithOneMessage) {
  GstBuffer* good = buffer_of({2 * 4 * 3, 3 * 4 * 3});
  {
    ti::gst::RgbdBufferView view(good, 4, 3);
    EXPECT_EQ(view.frame().width(), 4);
    EXPECT_EQ(view.frame().colour.type(), CV_8UC3);
  }
  gst_buffer_unref(good);
  GstBuffer* bad = buffer_of({2 * 4 * 3});
  EXPECT_EQ(error_of([&] { ti::gst::RgbdBufferView view(bad, 4, 3); }),
            "a video/x-ti-rgbd buffer of 4x3 needs two memories of 24 and 36 bytes (depth, "
            "colour); this one has 1 memories of 24 bytes in all");
  gst_buffer_unref(bad);
}

TEST(BufferViews, ClusterLayoutNamesTheMemoryAtFault) {
  GstBuffer* good = buffer_of({12, 12, 12, 36});
  EXPECT_EQ(error_of([&] { ti::gst::ClusterBufferView view(good, 4, 3); }), "(accepted)");
  gst_buffer_unref(good);
  GstBuffer* short_colour = buffer_of({12, 12, 12, 12});
  EXPECT_EQ(error_of([&] { ti::gst::ClusterBufferView::check(short_colour, 4, 3); }),
            "Malformed cluster buffer: memory 3 (colour) has 12 bytes, expected 36 for 4x3 RGB");
  gst_buffer_unref(short_colour);
  GstBuffer* three = buffer_of({12, 12, 12});
  EXPECT_EQ(error_of([&] { ti::gst::ClusterBufferView::check(three, 4, 3); }),
            "Malformed cluster buffer: 3 memory blocks, expected 4 (reference, second, third, "
            "colour)");
  gst_buffer_unref(three);
}

TEST(AggregatorTime, RunningTimeOfABufferInItsSegment) {
  GstSegment seg;
  gst_segment_init(&seg, GST_FORMAT_TIME);
  seg.start = GST_SECOND;
  seg.base = 5 * GST_SECOND;
  GstBuffer* b = gst_buffer_new();
  EXPECT_FALSE(ti::gst::running_time_of(seg, b));  // no PTS
  GST_BUFFER_PTS(b) = 3 * GST_SECOND;
  EXPECT_EQ(ti::gst::running_time_of(seg, b), 7 * GST_SECOND);
  GST_BUFFER_PTS(b) = 0;  // before the segment
  EXPECT_FALSE(ti::gst::running_time_of(seg, b));
  GstSegment bytes;
  gst_segment_init(&bytes, GST_FORMAT_BYTES);
  EXPECT_FALSE(ti::gst::running_time_of(bytes, b));
  gst_buffer_unref(b);
}

TEST(AggregatorTime, TheOutputSegmentFollowsAnInputsWhenItChangesWithTheOutputsPosition) {
  GstElement* element = GST_ELEMENT(gst_object_ref_sink(ti::test::make_test_aggregator()));
  GstAggregator* agg = GST_AGGREGATOR(element);
  auto out = [&] { return GST_AGGREGATOR_PAD(GST_AGGREGATOR_SRC_PAD(agg))->segment; };
  GstSegment a;
  gst_segment_init(&a, GST_FORMAT_TIME);
  a.start = 5 * GST_SECOND;
  a.base = GST_SECOND;
  a.position = 9 * GST_SECOND;  // the input's position is not the output's
  ti::gst::OutputSegment output;
  output.follow(agg, a);
  EXPECT_EQ(out().start, 5 * GST_SECOND);
  EXPECT_EQ(out().base, GST_SECOND);
  EXPECT_EQ(out().position, GST_CLOCK_TIME_NONE);  // the output's: none yet
  // The base class's segment set otherwise: the same input segment is not given again...
  GstSegment other = a;
  other.rate = 2;
  other.position = GST_CLOCK_TIME_NONE;
  gst_aggregator_update_segment(agg, &other);
  output.follow(agg, a);
  EXPECT_EQ(out().rate, 2);
  // ...until a flush forgets it.
  output.reset();
  output.follow(agg, a);
  EXPECT_EQ(out().rate, 1);
  // A new input segment keeps the output's position when it is past the start.
  ti::gst::advance_output_position(agg, 7 * GST_SECOND);
  GstSegment earlier = a;
  earlier.start = 3 * GST_SECOND;
  output.follow(agg, earlier);
  EXPECT_EQ(out().start, 3 * GST_SECOND);
  EXPECT_EQ(out().position, 7 * GST_SECOND);
  // ...and brings it up to the start when it is before.
  GstSegment later = a;
  later.start = 8 * GST_SECOND;
  output.follow(agg, later);
  EXPECT_EQ(out().position, 8 * GST_SECOND);
  gst_object_unref(element);
}
