// tiskeltrack: the tracker as an element, on fused studio clouds.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "common/shared_data.h"
#include "common/tracking_sources.h"
#include "gst/caps.h"
#include "gst/cloud_buffer.h"
#include "gst/media_types.h"
#include "gst/pose_meta.h"
#include "gst/skeleton_meta.h"
#include "io/skeleton_file.h"
#include "studio/calibration_pose.h"
#include "studio/performer_skeleton.h"
#include "studio/studio_rig.h"
#include "studio/surface_samples.h"

namespace {

std::string studio_pipeline(const std::string& track, int frames) {
  std::string desc = "tifuse name=f ! " + track + " ! appsink name=out sync=false";
  for (int i = 0; i < 12; ++i)
    desc += " tistudiosrc cluster=" + std::to_string(i) +
            " output=rgbd num-buffers=" + std::to_string(frames) + " ! queue ! f.sink_" +
            std::to_string(i);
  return desc;
}

struct TrackRun {
  int frames = 0, with_labels = 0, messages = 0;
  double error_sum = 0;
  int joints = 0;
  std::string error;
  std::vector<double> radii;  // of the last fit's skeleton
};

// Runs `desc` to the end: per buffer, the fitted joints against the studio's true ones.
TrackRun run(const std::string& desc) {
  TrackRun r;
  ti::test::Pipeline p(desc);
  if (!p)
    return r;
  p.play();
  for (;;) {
    GstSample* sample = p.pull_sample("out");
    if (!sample)
      break;
    GstBuffer* b = gst_sample_get_buffer(sample);
    const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(b);
    const ti::gst::PoseSample* truth = ti::gst::get_pose_meta(b);
    EXPECT_TRUE(fit);
    EXPECT_TRUE(truth);
    if (fit && truth) {
      for (std::size_t j = 0; j < fit->joint_positions_m.size(); ++j) {
        r.error_sum += (fit->joint_positions_m[j] - truth->joint_positions_m[j]).norm();
        ++r.joints;
      }
      if (fit->skeleton) {
        r.radii.clear();
        for (const ti::core::Link& l : fit->skeleton->links)
          r.radii.push_back(l.radius_m);
      }
      if (fit->labels) {
        EXPECT_EQ(fit->labels->size(), ti::gst::cloud_from_buffer(b).size());
        ++r.with_labels;
      }
    }
    ++r.frames;
    gst_sample_unref(sample);
  }
  for (const ti::test::Structure& m : p.bus().element_messages("ti-skeleton")) {
    const GstStructure* s = m.get();
    ++r.messages;
    const GValue* joints = gst_structure_get_value(s, "joint-positions");
    const GValue* names = gst_structure_get_value(s, "link-names");
    EXPECT_TRUE(joints && names);
    if (joints && names) {
      EXPECT_EQ(gst_value_array_get_size(joints), 3 * gst_value_array_get_size(names));
    }
    EXPECT_TRUE(gst_structure_has_field(s, "state"));
  }
  r.error = p.error();
  return r;
}

}  // namespace

// From the studio's pose meta: every cloud gets a fit within 3 cm of the true joints, a
// segmentation of its points, and a message.
TEST(SkelTrack, TracksFusedStudioCloudsFromThePoseMeta) {
  const TrackRun r = run(studio_pipeline("tiskeltrack post-messages=true", 30));
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.frames, 30);
  EXPECT_EQ(r.messages, 30);
  EXPECT_EQ(r.with_labels, 29);  // not the first frame, which initialises
  ASSERT_GT(r.joints, 0);
  const double mean = r.error_sum / r.joints;
  std::printf("mean joint error %.1f mm over %d frames\n", 1e3 * mean, r.frames);
  EXPECT_LT(mean, 0.03);
}

// Writes `skeleton` and the studio's first pose (t = 0, the tai-chi form's) to files.
void write_files(const ti::core::Skeleton& skeleton, const std::filesystem::path& skel_path,
                 const std::filesystem::path& pose_path) {
  ti::test::Pipeline probe("tistudiosrc output=rgbd num-buffers=1 ! appsink name=out");
  ASSERT_TRUE(probe);
  probe.play();
  GstSample* sample = probe.pull_sample("out");
  ASSERT_TRUE(sample);
  const ti::gst::PoseSample* truth = ti::gst::get_pose_meta(gst_sample_get_buffer(sample));
  ASSERT_TRUE(truth);
  std::ofstream(skel_path) << ti::io::write_skeleton_json(skeleton);
  std::ofstream(pose_path) << ti::io::write_pose_json(skeleton, truth->pose);
  gst_sample_unref(sample);
}

// From a skeleton file and a pose file instead (a real capture has no pose meta).
TEST(SkelTrack, TracksFromSkeletonAndPoseFiles) {
  const auto skel_path = ti::test::temp_path("skeleton.json");
  const auto pose_path = ti::test::temp_path("pose.json");
  write_files(ti::studio::performer_skeleton(), skel_path, pose_path);
  const TrackRun r = run(studio_pipeline(
      "tiskeltrack skeleton=" + skel_path.string() + " initial-pose=" + pose_path.string(), 15));
  std::filesystem::remove(skel_path);
  std::filesystem::remove(pose_path);
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.frames, 15);
  ASSERT_GT(r.joints, 0);
  EXPECT_LT(r.error_sum / r.joints, 0.03);
}

// A skeleton file whose radii are all 5 cm: radii=measure measures them from the first frame,
// and the meta carries the measured ones; radii=skeleton (and auto, for a JSON file) keeps 5 cm.
TEST(SkelTrack, MeasuresTheRadiiWhenAsked) {
  ti::core::Skeleton rough = ti::studio::performer_skeleton();
  for (ti::core::Link& l : rough.links)
    l.radius_m = 0.05;
  const auto skel_path = ti::test::temp_path("rough.json");
  const auto pose_path = ti::test::temp_path("rough-pose.json");
  write_files(rough, skel_path, pose_path);
  const std::string files =
      " skeleton=" + skel_path.string() + " initial-pose=" + pose_path.string();
  const TrackRun measured = run(studio_pipeline("tiskeltrack radii=measure" + files, 15));
  const TrackRun kept = run(studio_pipeline("tiskeltrack" + files, 3));  // auto, a JSON file
  const TrackRun kept_too = run(studio_pipeline("tiskeltrack radii=skeleton" + files, 3));
  std::filesystem::remove(skel_path);
  std::filesystem::remove(pose_path);
  EXPECT_EQ(measured.error, "");
  ASSERT_GT(measured.joints, 0);
  EXPECT_LT(measured.error_sum / measured.joints, 0.03);
  const ti::core::Skeleton studio = ti::studio::performer_skeleton();
  ASSERT_EQ(measured.radii.size(), studio.links.size());
  for (const char* name : {"pelvis", "forearm_l"}) {  // ranges that leave out 5 cm
    const int l = studio.require(name, "test");
    EXPECT_NEAR(measured.radii[l], studio.links[l].radius_m, 0.15 * studio.links[l].radius_m)
        << name;
  }
  for (const TrackRun* k : {&kept, &kept_too}) {
    EXPECT_EQ(k->error, "");
    ASSERT_EQ(k->radii.size(), studio.links.size());
    for (const double r : k->radii)
      EXPECT_EQ(r, 0.05);
  }
}

TEST(SkelTrack, ABrokenSkeletonFileIsAnErrorNamingIt) {
  const auto path = ti::test::temp_path("broken.json");
  std::ofstream(path) << "{\"skeleton_version\": 1, \"links\": [ {\"name\": \"a\"} ]}";
  const std::string e = ti::test::pipeline_error(
      "tistudiosrc output=rgbd num-buffers=1 ! tifuse ! tiskeltrack skeleton=" + path.string() +
      " ! fakesink");
  std::filesystem::remove(path);
  EXPECT_NE(e.find("broken.json"), std::string::npos) << e;
}

// A BVH file's hierarchy is a skeleton: it loads (a broken one would fail at start), and since it
// is not the studio performer's, the pose meta cannot give its first pose.
TEST(SkelTrack, ABvhHierarchyIsASkeleton) {
  const auto path = ti::test::shared_data("mocap/cmu/131_01.bvh");
  TI_REQUIRE_SHARED_DATA(path);
  const std::string e = ti::test::pipeline_error(
      "tistudiosrc output=rgbd num-buffers=1 ! tifuse ! tiskeltrack skeleton=" + path.string() +
      " ! fakesink");
  EXPECT_NE(e.find("not the skeleton of the stream's pose meta"), std::string::npos) << e;
  const auto broken = ti::test::temp_path("broken.bvh");
  std::ofstream(broken) << "HIERARCHY\nROOT Hips\n{\n";
  const std::string b = ti::test::pipeline_error(
      "tistudiosrc output=rgbd num-buffers=1 ! tifuse ! tiskeltrack skeleton=" + broken.string() +
      " ! fakesink");
  std::filesystem::remove(broken);
  EXPECT_NE(b.find("broken.bvh"), std::string::npos) << b;
}

TEST(SkelTrack, APoseFileWithoutASkeletonFileIsRefused) {
  const std::string e = ti::test::pipeline_error(
      "tistudiosrc output=rgbd num-buffers=1 ! tifuse ! tiskeltrack initial-pose=/nonexistent "
      "! fakesink");
  EXPECT_NE(e.find("needs its skeleton file"), std::string::npos) << e;
}

// Clouds without a pose meta and no files: dropped, with a message a second saying why, until
// the performer stands in a calibration pose; then the cloud passes with the measured skeleton.
TEST(SkelTrack, WithoutSkeletonWaitsForTheCalibrationPose) {
  ti::test::Harness h("tiskeltrack");
  h.set_src_caps("application/x-ti-cloud");
  ti::core::PointCloud cloud;
  cloud.push_back({0, 1, 0}, {1, 2, 3});
  EXPECT_EQ(h.push(ti::gst::cloud_to_buffer(cloud)), GST_FLOW_OK);
  EXPECT_EQ(h.try_pull(), nullptr);
  const ti::test::Structure st = h.bus().element_message();
  ASSERT_TRUE(st);
  ASSERT_TRUE(gst_structure_has_name(st.get(), "ti-skeltrack-waiting"));
  EXPECT_NE(std::string(gst_structure_get_string(st.get(), "reason")).find("nobody in view"),
            std::string::npos);
  EXPECT_TRUE(h.bus().errors().empty());

  ti::studio::StudioSettings settings;
  settings.start_pose = ti::studio::CalibrationPose::kA;
  const auto performer = ti::test::make_performer(settings);
  GstBuffer* in = ti::gst::cloud_to_buffer(
      ti::studio::sample_surface(performer->body(), performer->pose(0.5), 40000, 2));
  GST_BUFFER_PTS(in) = GST_SECOND;
  ASSERT_EQ(h.push(in), GST_FLOW_OK);
  GstBuffer* out = h.pull();
  ASSERT_NE(out, nullptr);
  const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(out);
  ASSERT_NE(fit, nullptr);
  EXPECT_EQ(fit->skeleton->size(), 17);
  EXPECT_EQ(fit->state, "tracking");
  gst_buffer_unref(out);
}

// A buffer that is not a cloud is an error, not a crash.
TEST(SkelTrack, ABadCloudBufferIsAnError) {
  ti::test::Harness h("tiskeltrack");
  h.set_src_caps("application/x-ti-cloud");
  GstBuffer* b = gst_buffer_new_allocate(nullptr, 7, nullptr);
  gst_buffer_memset(b, 0, 0xff, 7);
  EXPECT_EQ(h.push(b), GST_FLOW_ERROR);
}

// Caps whose `views` are not calibrations are refused with a message naming the field, for the
// tracker and for the encoder that tracks by itself.
TEST(SkelTrack, MalformedViewsInTheCapsAreAnError) {
  for (const char* element : {"tiskeltrack", "tiskelenc"}) {
    ti::test::Harness h(element);
    h.set_src_caps("application/x-ti-cloud, views=(string)<\"K=1,2\">");
    ti::core::PointCloud cloud;
    cloud.push_back({0, 1, 0}, {1, 2, 3});
    EXPECT_NE(h.push(ti::gst::cloud_to_buffer(cloud)), GST_FLOW_OK) << element;
    const std::vector<std::string> errors = h.bus().errors();
    ASSERT_FALSE(errors.empty()) << element;
    const std::string& text = errors[0];
    EXPECT_NE(text.find("'views', element 0"), std::string::npos) << element << ": " << text;
  }
}

// tifuse's `views` reach the tracker: the stats count the cameras of the input caps.
TEST(SkelTrack, TakesTheViewsOfTheCaps) {
  ti::test::Harness h("tiskeltrack");
  GstCaps* caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, {15, 1});
  const ti::core::Rig rig = ti::studio::make_studio_rig();
  ti::gst::set_cloud_views(caps, {rig.clusters[0].camera(ti::core::CameraRole::kReference),
                                  rig.clusters[1].camera(ti::core::CameraRole::kReference)});
  h.set_src_caps(caps);
  // Caps reach the element with the first buffer; this one fails for want of a skeleton.
  ti::core::PointCloud cloud;
  cloud.push_back({0, 1, 0}, {1, 2, 3});
  h.push(ti::gst::cloud_to_buffer(cloud));
  GstStructure* stats = nullptr;
  g_object_get(h.element(), "stats", &stats, nullptr);
  ASSERT_TRUE(stats);
  guint views = 0;
  EXPECT_TRUE(gst_structure_get_uint(stats, "views", &views));
  EXPECT_EQ(views, 2u);
  gst_structure_free(stats);
}
