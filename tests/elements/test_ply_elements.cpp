// tiplyenc / tiplydec through GstHarness. The plugin is found through GST_PLUGIN_PATH (set by
// meson test to the build tree).
#include <gst/base/gsttypefindhelper.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "common/random_cloud.h"
#include "gst/cloud_buffer.h"
#include "io/ply.h"

using ti::core::PointCloud;

namespace {

using ti::test::buffer_bytes;
using ti::test::Harness;
using ti::test::random_cloud;

GstBuffer* bytes_buffer(const std::vector<std::uint8_t>& bytes, std::size_t from = 0,
                        std::size_t n = SIZE_MAX) {
  n = std::min(n, bytes.size() - from);
  return gst_buffer_new_memdup(bytes.data() + from, n);
}

// True when `caps` equals the caps described by `text`.
bool caps_is(GstCaps* caps, const char* text) {
  GstCaps* want = gst_caps_from_string(text);
  const bool same = gst_caps_is_equal(caps, want);
  gst_caps_unref(want);
  return same;
}

}  // namespace

TEST(TiPlyEnc, WritesEveryFormatReadableBackExactly) {
  for (const char* format : {"ascii", "binary-little-endian", "binary-big-endian"}) {
    Harness h("tiplyenc");
    gst_util_set_object_arg(G_OBJECT(h->element), "format", format);
    gst_harness_set_src_caps_str(h.get(), "application/x-ti-cloud, framerate=15/1");
    const PointCloud cloud = random_cloud(300, 1);
    GstBuffer* in = ti::gst::cloud_to_buffer(cloud);
    GST_BUFFER_PTS(in) = 5 * GST_SECOND;
    ASSERT_EQ(gst_harness_push(h.get(), in), GST_FLOW_OK);
    GstBuffer* out = gst_harness_pull(h.get());
    ASSERT_NE(out, nullptr);
    EXPECT_EQ(GST_BUFFER_PTS(out), 5 * GST_SECOND);
    const auto bytes = buffer_bytes(out);
    const auto r = ti::io::read_ply(bytes, true);
    ASSERT_EQ(r.status, ti::io::PlyStatus::kComplete) << r.error;
    EXPECT_EQ(r.cloud, cloud) << format;
    const std::string head(bytes.begin(), bytes.begin() + 40);
    EXPECT_NE(head.find(std::string("format ") + (format[0] == 'a'   ? "ascii"
                                                  : format[7] == 'l' ? "binary_little_endian"
                                                                     : "binary_big_endian")),
              std::string::npos)
        << head;
    gst_buffer_unref(out);
    GstCaps* caps = gst_pad_get_current_caps(h->sinkpad);
    ASSERT_NE(caps, nullptr);
    EXPECT_TRUE(caps_is(caps, "application/x-ply, framerate=15/1"));
    gst_caps_unref(caps);
  }
}

TEST(TiPlyEnc, WriteClusterFalseDropsTheProperty) {
  Harness h("tiplyenc");
  g_object_set(h->element, "write-cluster", FALSE, nullptr);
  gst_harness_set_src_caps_str(h.get(), "application/x-ti-cloud");
  ASSERT_EQ(gst_harness_push(h.get(), ti::gst::cloud_to_buffer(random_cloud(10, 2))), GST_FLOW_OK);
  GstBuffer* out = gst_harness_pull(h.get());
  const auto r = ti::io::read_ply(buffer_bytes(out), true);
  gst_buffer_unref(out);
  ASSERT_EQ(r.status, ti::io::PlyStatus::kComplete);
  EXPECT_FALSE(r.cloud.has_cluster());
}

TEST(TiPlyEnc, InvalidCloudBufferIsAStreamError) {
  Harness h("tiplyenc");
  gst_harness_set_src_caps_str(h.get(), "application/x-ti-cloud");
  GstBuffer* in = ti::gst::cloud_to_buffer(random_cloud(10, 3));
  gst_buffer_set_size(in, 100);
  EXPECT_EQ(gst_harness_push(h.get(), in), GST_FLOW_ERROR);
  EXPECT_EQ(
      h.error(),
      "Invalid point cloud buffer: cloud buffer of 100 bytes disagrees with its header (10 points "
      "with cluster index need 192 bytes)");
}

TEST(TiPlyDec, DecodesOneFilePerBufferKeepingTimestamps) {
  Harness h("tiplydec");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  for (int i = 0; i < 3; ++i) {
    const PointCloud cloud = random_cloud(100 + i, 10 + i, i != 1);
    GstBuffer* in = bytes_buffer(ti::io::write_ply(cloud, {ti::io::PlyFormat::kAscii, true, ""}));
    GST_BUFFER_PTS(in) = i * 100 * GST_MSECOND;
    GST_BUFFER_DURATION(in) = 100 * GST_MSECOND;
    ASSERT_EQ(gst_harness_push(h.get(), in), GST_FLOW_OK);
    GstBuffer* out = gst_harness_pull(h.get());
    EXPECT_EQ(GST_BUFFER_PTS(out), i * 100 * GST_MSECOND);
    EXPECT_EQ(GST_BUFFER_DURATION(out), 100 * GST_MSECOND);
    EXPECT_EQ(ti::gst::cloud_from_buffer(out), cloud);
    gst_buffer_unref(out);
  }
  GstStructure* stats = nullptr;
  g_object_get(h->element, "stats", &stats, nullptr);
  guint64 files = 0, points = 0;
  gst_structure_get_uint64(stats, "files", &files);
  gst_structure_get_uint64(stats, "points", &points);
  EXPECT_EQ(files, 3u);
  EXPECT_EQ(points, 303u);
  gst_structure_free(stats);
}

TEST(TiPlyDec, CountsTimestampsFromTheFramerateWhenInputHasNone) {
  Harness h("tiplydec");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply, framerate=(fraction)25/1");
  const auto bytes = ti::io::write_ply(random_cloud(5, 4), {});
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(bytes)), GST_FLOW_OK);
    GstBuffer* out = gst_harness_pull(h.get());
    EXPECT_EQ(GST_BUFFER_PTS(out), i * 40 * GST_MSECOND);
    EXPECT_EQ(GST_BUFFER_DURATION(out), 40 * GST_MSECOND);
    gst_buffer_unref(out);
  }
  GstCaps* caps = gst_pad_get_current_caps(h->sinkpad);
  EXPECT_TRUE(caps_is(caps, "application/x-ti-cloud, framerate=25/1"));
  gst_caps_unref(caps);
}

TEST(TiPlyDec, TruncatedOrLyingFilesAreStreamErrors) {
  const auto good = ti::io::write_ply(random_cloud(50, 5), {});
  {
    Harness h("tiplydec frame-per-buffer=true");
    gst_harness_set_src_caps_str(h.get(), "application/x-ply");
    EXPECT_EQ(gst_harness_push(h.get(), bytes_buffer(good, 0, good.size() - 7)), GST_FLOW_ERROR);
    const std::string err = h.error();
    EXPECT_EQ(
        err.rfind("Cannot decode PLY file 0: truncated: the header declares 'element vertex 50'",
                  0),
        0u)
        << err;
  }
  {
    // Declares fewer points than the file holds.
    std::string text(good.begin(), good.end());
    text.replace(text.find("vertex 50"), 9, "vertex 40");
    Harness h("tiplydec frame-per-buffer=true");
    gst_harness_set_src_caps_str(h.get(), "application/x-ply");
    EXPECT_EQ(gst_harness_push(h.get(), gst_buffer_new_memdup(text.data(), text.size())),
              GST_FLOW_ERROR);
    EXPECT_EQ(
        h.error(),
        "Cannot decode PLY file 0: 160 bytes follow the data the header declares (a wrong count?)");
  }
  {
    Harness h("tiplydec frame-per-buffer=true");
    gst_harness_set_src_caps_str(h.get(), "application/x-ply");
    const std::string junk = "this is not a point cloud";
    EXPECT_EQ(gst_harness_push(h.get(), gst_buffer_new_memdup(junk.data(), junk.size())),
              GST_FLOW_ERROR);
    EXPECT_EQ(h.error(), "Cannot decode PLY file 0: not a PLY file (it does not start with 'ply')");
  }
}

TEST(TiPlyDec, ByteStreamModeSplitsConcatenatedFiles) {
  Harness h("tiplydec frame-per-buffer=false");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  const PointCloud a = random_cloud(250, 7, false), b = random_cloud(400, 6);
  std::vector<std::uint8_t> stream =
      ti::io::write_ply(a, {ti::io::PlyFormat::kBinaryBigEndian, true, ""});
  const auto text = ti::io::write_ply(b, {ti::io::PlyFormat::kAscii, true, ""});
  stream.insert(stream.end(), text.begin(), text.end());
  for (std::size_t off = 0; off < stream.size(); off += 1000)
    ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(stream, off, 1000)), GST_FLOW_OK);
  // A fixed-size binary file is out as soon as its last byte is in; the ASCII one may wait for
  // more data, here for the end of the stream.
  ASSERT_GE(gst_harness_buffers_in_queue(h.get()), 1u);
  EXPECT_TRUE(gst_harness_push_event(h.get(), gst_event_new_eos()));
  EXPECT_EQ(h.error(), "");
  ASSERT_EQ(gst_harness_buffers_in_queue(h.get()), 2u);
  GstBuffer* out = gst_harness_pull(h.get());
  EXPECT_EQ(ti::gst::cloud_from_buffer(out), a);
  gst_buffer_unref(out);
  out = gst_harness_pull(h.get());
  EXPECT_EQ(ti::gst::cloud_from_buffer(out), b);
  gst_buffer_unref(out);
}

TEST(TiPlyDec, ByteStreamEndingMidFileIsAnError) {
  Harness h("tiplydec frame-per-buffer=false");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  const auto bytes = ti::io::write_ply(random_cloud(100, 8), {});
  ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(bytes, 0, bytes.size() / 2)), GST_FLOW_OK);
  EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), 0u);
  EXPECT_FALSE(gst_harness_push_event(h.get(), gst_event_new_eos()));
  const std::string err = h.error();
  EXPECT_EQ(err.rfind("Cannot decode PLY file 0: truncated", 0), 0u) << err;
}

TEST(TiPlyEncDec, ChainRoundTripsEveryFormat) {
  for (const char* format : {"ascii", "binary-little-endian", "binary-big-endian"}) {
    const std::string desc = std::string("tiplyenc format=") + format + " ! tiplydec";
    Harness h(desc);
    h.set_src_caps("application/x-ti-cloud, framerate=30/1");
    const PointCloud cloud = random_cloud(1000, 9);
    ASSERT_EQ(h.push(ti::gst::cloud_to_buffer(cloud)), GST_FLOW_OK);
    GstBuffer* out = h.pull();
    EXPECT_EQ(ti::gst::cloud_from_buffer(out), cloud) << format;
    gst_buffer_unref(out);
  }
}

TEST(PlyTypeFind, RecognisesPlyAndNothingElse) {
  const auto bytes = ti::io::write_ply(random_cloud(3, 11), {});
  GstTypeFindProbability prob = GST_TYPE_FIND_NONE;
  GstCaps* caps = gst_type_find_helper_for_data(nullptr, bytes.data(), bytes.size(), &prob);
  ASSERT_NE(caps, nullptr);
  EXPECT_TRUE(caps_is(caps, "application/x-ply"));
  EXPECT_EQ(prob, GST_TYPE_FIND_MAXIMUM);
  gst_caps_unref(caps);
  const std::string crlf = "ply\r\nformat ascii 1.0\r\nelement vertex 0\r\nend_header\r\n";
  caps = gst_type_find_helper_for_data(nullptr, reinterpret_cast<const guint8*>(crlf.data()),
                                       crlf.size(), &prob);
  ASSERT_NE(caps, nullptr);
  EXPECT_TRUE(caps_is(caps, "application/x-ply"));
  gst_caps_unref(caps);
  const std::string other = "plywood is not a point cloud";
  caps = gst_type_find_helper_for_data(nullptr, reinterpret_cast<const guint8*>(other.data()),
                                       other.size(), &prob);
  if (caps) {
    EXPECT_FALSE(caps_is(caps, "application/x-ply"));
    gst_caps_unref(caps);
  }
}

TEST(TiPlyDec, ByteSegmentsBecomeTimeAndTheFirstBufferIsDiscont) {
  Harness h("tiplydec");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply, framerate=10/1");
  // Replace the harness's TIME segment by the BYTES segment real sources send.
  GstSegment bytes;
  gst_segment_init(&bytes, GST_FORMAT_BYTES);
  GstEvent* seg = gst_event_new_segment(&bytes);
  const guint32 seqnum = gst_event_get_seqnum(seg);
  ASSERT_TRUE(gst_harness_push_event(h.get(), seg));
  const auto ply = ti::io::write_ply(random_cloud(4, 12), {});
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(ply)), GST_FLOW_OK);
  GstEvent* ev;
  GstEvent* out_seg = nullptr;
  while ((ev = gst_harness_try_pull_event(h.get()))) {
    if (GST_EVENT_TYPE(ev) == GST_EVENT_SEGMENT)
      gst_event_replace(&out_seg, ev);
    gst_event_unref(ev);
  }
  ASSERT_NE(out_seg, nullptr);
  const GstSegment* s;
  gst_event_parse_segment(out_seg, &s);
  EXPECT_EQ(s->format, GST_FORMAT_TIME);
  EXPECT_EQ(gst_event_get_seqnum(out_seg), seqnum);
  gst_event_unref(out_seg);
  GstBuffer* first = gst_harness_pull(h.get());
  GstBuffer* second = gst_harness_pull(h.get());
  EXPECT_TRUE(GST_BUFFER_IS_DISCONT(first));
  EXPECT_FALSE(GST_BUFFER_IS_DISCONT(second));
  EXPECT_EQ(GST_BUFFER_PTS(second), 100 * GST_MSECOND);
  gst_buffer_unref(first);
  gst_buffer_unref(second);
}

TEST(TiPlyDec, ByteStreamTimestampsFilesThatStartInsideABuffer) {
  Harness h("tiplydec frame-per-buffer=false");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply, framerate=4/1");
  std::vector<std::uint8_t> two = ti::io::write_ply(random_cloud(3, 13), {});
  const auto second = ti::io::write_ply(random_cloud(5, 14), {});
  two.insert(two.end(), second.begin(), second.end());
  GstBuffer* in = bytes_buffer(two);
  GST_BUFFER_PTS(in) = 2 * GST_SECOND;
  ASSERT_EQ(gst_harness_push(h.get(), in), GST_FLOW_OK);
  ASSERT_EQ(gst_harness_buffers_in_queue(h.get()), 2u);
  GstBuffer* a = gst_harness_pull(h.get());
  GstBuffer* b = gst_harness_pull(h.get());
  // The first file starts the input buffer and takes its time; the second follows one frame on.
  EXPECT_EQ(GST_BUFFER_PTS(a), 2 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(a), 250 * GST_MSECOND);
  EXPECT_EQ(GST_BUFFER_PTS(b), 2250 * GST_MSECOND);
  EXPECT_EQ(ti::gst::cloud_from_buffer(b).size(), 5u);
  gst_buffer_unref(a);
  gst_buffer_unref(b);
}

TEST(TiPlyDec, FlushDropsAPartialFile) {
  Harness h("tiplydec frame-per-buffer=false");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  const auto ply = ti::io::write_ply(random_cloud(50, 15), {});
  ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(ply, 0, 300)), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(h.get(), gst_event_new_flush_start()));
  ASSERT_TRUE(gst_harness_push_event(h.get(), gst_event_new_flush_stop(TRUE)));
  GstSegment seg;
  gst_segment_init(&seg, GST_FORMAT_BYTES);
  ASSERT_TRUE(gst_harness_push_event(h.get(), gst_event_new_segment(&seg)));
  // Without the flush, these bytes would continue the first file and fail.
  ASSERT_EQ(gst_harness_push(h.get(), bytes_buffer(ply)), GST_FLOW_OK);
  GstBuffer* out = gst_harness_pull(h.get());
  EXPECT_EQ(ti::gst::cloud_from_buffer(out).size(), 50u);
  EXPECT_TRUE(GST_BUFFER_IS_DISCONT(out));
  gst_buffer_unref(out);
}

TEST(TiPlyDec, MaxFileSizeBoundsWhatIsBuffered) {
  Harness h("tiplydec frame-per-buffer=false max-file-size=10000");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  auto ply = ti::io::write_ply(random_cloud(10, 16), {});
  std::string text(ply.begin(), ply.end());
  text.replace(text.find("vertex 10"), 9, "vertex 100000");
  EXPECT_EQ(gst_harness_push(h.get(), gst_buffer_new_memdup(text.data(), text.size())),
            GST_FLOW_ERROR);
  const std::string err = h.error();
  EXPECT_NE(err.find("bytes, more than max-file-size (10000)"), std::string::npos) << err;
}

TEST(TiPlyDec, RefusedCapsMeanNotNegotiated) {
  Harness h("tiplydec");
  gst_harness_set_sink_caps_str(h.get(), "application/x-something-else");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  const auto ply = ti::io::write_ply(random_cloud(3, 17), {});
  EXPECT_EQ(gst_harness_push(h.get(), bytes_buffer(ply)), GST_FLOW_NOT_NEGOTIATED);
  EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), 0u);
}

TEST(TiPlyDec, TruncationInFramePerBufferModeSaysTheDefaultReadsAStream) {
  Harness h("tiplydec frame-per-buffer=true");
  gst_harness_set_src_caps_str(h.get(), "application/x-ply");
  const auto ply = ti::io::write_ply(random_cloud(1000, 18), {});
  EXPECT_EQ(gst_harness_push(h.get(), bytes_buffer(ply, 0, 4096)), GST_FLOW_ERROR);
  const std::string err = h.error();
  EXPECT_NE(err.find("the default, frame-per-buffer=false, reads files cut anywhere"),
            std::string::npos)
      << err;
}

// The filesrc case: by default a file larger than a block is read whole, whatever its format.
TEST(TiPlyDec, DefaultReadsAFileCutIntoBlocks) {
  for (const auto format : {ti::io::PlyFormat::kAscii, ti::io::PlyFormat::kBinaryLittleEndian}) {
    Harness h("tiplydec");
    gst_harness_set_src_caps_str(h.get(), "application/x-ply");
    const PointCloud cloud = random_cloud(3000, 19);
    const auto ply = ti::io::write_ply(cloud, {format, true, ""});
    ASSERT_GT(ply.size(), 3 * 4096u);
    for (std::size_t at = 0; at < ply.size(); at += 4096)
      ASSERT_EQ(gst_harness_push(
                    h.get(), bytes_buffer(ply, at, std::min<std::size_t>(4096, ply.size() - at))),
                GST_FLOW_OK);
    // An ASCII file is known complete only at the end of the stream (or of more data).
    ASSERT_TRUE(gst_harness_push_event(h.get(), gst_event_new_eos()));
    EXPECT_EQ(gst_harness_buffers_in_queue(h.get()), 1u);
    GstBuffer* out = gst_harness_pull(h.get());
    EXPECT_EQ(ti::gst::cloud_from_buffer(out), cloud);
    gst_buffer_unref(out);
  }
}
