// ticompare: frames matched by time, the figures posted per frame against lib/metrics, the
// summary, unmatched frames, and bad input.
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common/element_harness.h"
#include "gst/cloud_buffer.h"
#include "gst/pose_meta.h"
#include "metrics/cloud_quality.h"

namespace {

// A coloured box surface, 0.5 x 1.2 x 0.3 m around (0, 0.9, 0), sampled on a 1 cm grid.
ti::core::PointCloud box(float dx = 0) {
  ti::core::PointCloud c;
  for (int i = 0; i <= 50; ++i)
    for (int j = 0; j <= 120; ++j) {
      const float x = -0.25f + 0.01f * i + dx, y = 0.3f + 0.01f * j;
      const ti::core::Rgb8 col{std::uint8_t(100 + i), std::uint8_t(j), 60};
      c.push_back({x, y, 0.15f}, col);
      c.push_back({x, y, -0.15f}, col);
    }
  return c;
}

struct Outcome {
  std::vector<ti::test::Structure> frames;  // ti-compare messages
  ti::test::Structure summary;
  std::string error;
  int passed = 0;  // buffers out of the source pad
};

GstBuffer* stamped(GstBuffer* b, int frame) {
  GST_BUFFER_PTS(b) = gst_util_uint64_scale(GST_SECOND, guint64(frame), 15);
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

// Runs reference frames `ref` (cloud, frame index) and test frames through ticompare; `pose`,
// when given, is attached to every reference frame.
void run(const std::vector<std::pair<ti::core::PointCloud, int>>& ref,
         const std::vector<std::pair<GstBuffer*, int>>& test, Outcome& out,
         const std::string& props = "render-width=160 render-height=120",
         const ti::gst::PoseSample* pose = nullptr) {
  ti::test::Pipeline p(
      "appsrc name=r format=time caps=application/x-ti-cloud,framerate=15/1 ! c.reference "
      "appsrc name=t format=time caps=application/x-ti-cloud,framerate=15/1 ! c.test "
      "ticompare name=c " +
      props + " ! appsink name=out sync=false emit-signals=false wait-on-eos=false");
  ASSERT_TRUE(p);
  p.play();
  for (const auto& [cloud, frame] : ref) {
    GstBuffer* b = ti::gst::cloud_to_buffer(cloud);
    if (pose)
      ti::gst::add_pose_meta(b, *pose);
    p.push("r", stamped(b, frame));
  }
  p.end_of_stream("r");
  for (const auto& [buffer, frame] : test)
    p.push("t", stamped(buffer, frame));
  p.end_of_stream("t");
  ti::test::Pipeline::Run run = p.run_until_eos(60 * GST_SECOND);
  if (!run.eos && run.error.empty())
    ADD_FAILURE() << "no end of stream within 60 s";
  out.error = run.error;
  for (ti::test::Structure& s : run.element_messages) {
    if (gst_structure_has_name(s.get(), "ti-compare"))
      out.frames.push_back(std::move(s));
    else if (gst_structure_has_name(s.get(), "ti-compare-summary"))
      out.summary = std::move(s);
  }
  while (GstSample* s = p.pull_sample("out", 0)) {
    ++out.passed;
    gst_sample_unref(s);
  }
}

double field(const GstStructure* s, const char* name) {
  double v = std::nan("");
  EXPECT_TRUE(gst_structure_get_double(s, name, &v)) << name;
  return v;
}

guint64 count(const GstStructure* s, const char* name) {
  guint64 v = 0;
  EXPECT_TRUE(gst_structure_get_uint64(s, name, &v)) << name;
  return v;
}

double field(const ti::test::Structure& s, const char* name) {
  return field(s.get(), name);
}

guint64 count(const ti::test::Structure& s, const char* name) {
  return count(s.get(), name);
}

TEST(Compare, IdenticalStreamsAreInfinite) {
  Outcome r;
  run({{box(), 0}, {box(), 1}, {box(), 2}},
      {{ti::gst::cloud_to_buffer(box()), 0},
       {ti::gst::cloud_to_buffer(box()), 1},
       {ti::gst::cloud_to_buffer(box()), 2}},
      r);
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 3u);
  for (const ti::test::Structure& frame : r.frames) {
    const GstStructure* s = frame.get();
    EXPECT_TRUE(std::isinf(field(s, "psnr-db")));
    EXPECT_TRUE(std::isinf(field(s, "d1-psnr-db")));
    EXPECT_EQ(field(s, "mean-distance-mm"), 0);
  }
  ASSERT_TRUE(r.summary);
  EXPECT_EQ(count(r.summary, "frames"), 3u);
  EXPECT_EQ(count(r.summary, "psnr-db-identical"), 3u);
  EXPECT_EQ(count(r.summary, "unmatched-test"), 0u);
  EXPECT_EQ(r.passed, 3);
}

TEST(Compare, TheFiguresAreLibMetricsOnes) {
  Outcome r;
  run({{box(), 0}, {box(), 1}},
      {{ti::gst::cloud_to_buffer(box(0.002f)), 0}, {ti::gst::cloud_to_buffer(box(0.004f)), 1}}, r);
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 2u);
  // Shifts below half the 1 cm grid: every point's nearest neighbour is its own original.
  const auto near = ti::metrics::cloud_quality(box(), box(0.002f));
  const auto far = ti::metrics::cloud_quality(box(), box(0.004f));
  EXPECT_GT(near.d1_psnr_db, far.d1_psnr_db);
  EXPECT_NEAR(field(r.frames[0], "d1-psnr-db"), near.d1_psnr_db, 1e-9);
  EXPECT_NEAR(field(r.frames[1], "d1-psnr-db"), far.d1_psnr_db, 1e-9);
  EXPECT_NEAR(field(r.frames[1], "mean-distance-mm"), 1e3 * far.test_to_reference.mean_distance_m,
              1e-9);
  EXPECT_NEAR(field(r.frames[0], "peak-m"), 1.2, 1e-5);
  EXPECT_EQ(count(r.frames[1], "timestamp"), GST_SECOND / 15);
  // Rendered: finite, and worse for the larger shift.
  EXPECT_GT(field(r.frames[0], "psnr-db"), field(r.frames[1], "psnr-db"));
  ASSERT_TRUE(r.summary);
  EXPECT_NEAR(field(r.summary, "d1-psnr-db-mean"), (near.d1_psnr_db + far.d1_psnr_db) / 2, 1e-9);
  EXPECT_NEAR(field(r.summary, "d1-psnr-db-min"), far.d1_psnr_db, 1e-9);
}

TEST(Compare, FramesWithoutAPartnerAreCountedAndTheTestStreamPassesOn) {
  // Reference at frames 0, 1, 2; test at 0, 2, 3: 0 and 2 match, reference 1 and test 3 do not.
  Outcome r;
  run({{box(), 0}, {box(), 1}, {box(), 2}},
      {{ti::gst::cloud_to_buffer(box()), 0},
       {ti::gst::cloud_to_buffer(box()), 2},
       {ti::gst::cloud_to_buffer(box()), 3}},
      r, "rendered=false");
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(count(r.frames[0], "timestamp"), 0u);
  EXPECT_EQ(count(r.frames[1], "timestamp"), gst_util_uint64_scale(GST_SECOND, 2, 15));
  EXPECT_FALSE(gst_structure_has_field(r.frames[0].get(), "psnr-db"));  // rendered=false
  ASSERT_TRUE(r.summary);
  EXPECT_EQ(count(r.summary, "unmatched-reference"), 1u);
  EXPECT_EQ(count(r.summary, "unmatched-test"), 1u);
  EXPECT_EQ(r.passed, 3);
}

TEST(Compare, AGapIsAnUnmatchedFrameNotAnError) {
  // What the base class makes of a GAP event: an empty buffer flagged GAP.
  GstBuffer* gap = gst_buffer_new();
  GST_BUFFER_FLAG_SET(gap, GST_BUFFER_FLAG_GAP);
  Outcome r;
  run({{box(), 0}, {box(), 1}}, {{ti::gst::cloud_to_buffer(box()), 0}, {gap, 1}}, r,
      "rendered=false");
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 1u);
  ASSERT_TRUE(r.summary);
  EXPECT_EQ(count(r.summary, "unmatched-test"), 1u);
  EXPECT_EQ(count(r.summary, "unmatched-reference"), 1u);
  EXPECT_EQ(r.passed, 1);  // the gap is not passed on
}

// The box's two faces as a mesh, coloured as box() colours them at its corners (the blend inside is
// linear in the same way): the true surface of box().
ti::gst::PoseSample true_box() {
  auto surface = std::make_shared<ti::gst::TrueSurfaceSample>();
  auto triangles = std::make_shared<std::vector<std::array<int, 3>>>();
  for (const float z : {0.15f, -0.15f}) {
    const int base = int(surface->positions.size());
    for (const auto& [i, j] : {std::pair{0, 0}, {50, 0}, {50, 120}, {0, 120}}) {
      surface->positions.emplace_back(-0.25f + 0.01f * float(i), 0.3f + 0.01f * float(j), z);
      surface->rgb.push_back({float(100 + i), float(j), 60});
    }
    triangles->push_back({base, base + 1, base + 2});
    triangles->push_back({base, base + 2, base + 3});
  }
  surface->triangles = triangles;
  ti::gst::PoseSample pose;
  pose.surface = surface;
  return pose;
}

// With fidelity, both clouds are measured against the true surface of the reference's meta: the
// reference lies on it, the test cloud 1 cm off it (each face moved 1 cm in z).
TEST(Compare, FidelityMeasuresBothCloudsAgainstTheTrueSurface) {
  ti::core::PointCloud off = box();
  for (std::size_t i = 0; i < off.size(); ++i)
    off.set_position(i, off.position(i) + Eigen::Vector3f(0, 0, 0.01f));
  const ti::gst::PoseSample pose = true_box();
  Outcome r;
  run({{box(), 0}, {box(), 1}},
      {{ti::gst::cloud_to_buffer(off), 0}, {ti::gst::cloud_to_buffer(off), 1}}, r,
      "render-width=160 render-height=120 fidelity=true", &pose);
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 2u);
  for (const ti::test::Structure& frame : r.frames) {
    const GstStructure* s = frame.get();
    EXPECT_NEAR(field(s, "surface-mean-mm"), 10, 0.01);
    EXPECT_NEAR(field(s, "surface-p95-mm"), 10, 0.01);
    EXPECT_LT(field(s, "reference-surface-mean-mm"), 0.01);
    // The reference is drawn nearly as the true surface is (the same colours, another sampling);
    // the test cloud, off the surface, worse.
    EXPECT_GT(field(s, "reference-fidelity-psnr-db"), field(s, "fidelity-psnr-db"));
    EXPECT_TRUE(std::isfinite(field(s, "fidelity-foreground-psnr-db")));
  }
  ASSERT_TRUE(r.summary);
  EXPECT_NEAR(field(r.summary, "surface-mean-mm-mean"), 10, 0.01);
  EXPECT_TRUE(std::isfinite(field(r.summary, "reference-fidelity-psnr-db-mean")));
}

// Without a true surface in the reference's meta, fidelity=true compares as before (a warning,
// no error) and leaves the fidelity fields out.
TEST(Compare, FidelityWithoutATrueSurfaceLeavesItOut) {
  Outcome r;
  run({{box(), 0}}, {{ti::gst::cloud_to_buffer(box()), 0}}, r,
      "render-width=160 render-height=120 fidelity=true");
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_FALSE(gst_structure_has_field(r.frames[0].get(), "fidelity-psnr-db"));
  EXPECT_TRUE(std::isinf(field(r.frames[0], "psnr-db")));
}

TEST(Compare, ABadCloudBufferIsAnErrorNamingIt) {
  GstBuffer* bad = gst_buffer_new_allocate(nullptr, 7, nullptr);
  gst_buffer_memset(bad, 0, 0xff, 7);
  Outcome r;
  run({{box(), 0}}, {{bad, 0}}, r);
  EXPECT_NE(r.error.find("Cannot compare the clouds"), std::string::npos) << r.error;
}

}  // namespace
