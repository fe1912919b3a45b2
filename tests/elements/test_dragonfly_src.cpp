// tidragonflysrc without hardware: the bin's configuration from the rig (inspected in READY),
// configuration errors, and the bus check that fails without the cameras. The GUIDs used here
// belong to no real camera, so the test also holds on a machine with an IEEE 1394 bus.
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cluster_frames.h"
#include "common/element_harness.h"
#include "common/gst_helpers.h"
#include "core/rig.h"
#include "io/rig_file.h"
#include "studio/studio_rig.h"

using ti::test::temp_path;

namespace {

constexpr const char* kRoles[4] = {"reference", "second", "third", "colour"};

std::string lower(std::string s) {
  for (char& c : s)
    c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The studio rig (320x240) with GUIDs 00b09d01fe00<cluster><role> and, for cluster 2, a trigger.
ti::core::Rig rig_with_guids() {
  ti::core::Rig rig = ti::studio::make_studio_rig();
  for (ti::core::Cluster& c : rig.clusters) {
    for (int r = 0; r < 4; ++r) {
      char guid[17];
      std::snprintf(guid, sizeof guid, "00b09d01fe00%02x%02x", c.id, r);
      c.guids[r] = guid;
    }
  }
  rig.clusters[2].trigger = ti::core::Trigger{14, 0};
  return rig;
}

std::string guid_of(int cluster, int role) {
  char guid[17];
  std::snprintf(guid, sizeof guid, "00b09d01fe00%02x%02x", cluster, role);
  return guid;
}

class DragonflySrc : public ::testing::Test {
 protected:
  void SetUp() override {
    ti::io::save_rig(rig_with_guids(), rig_path_);
    element_.reset(gst_element_factory_make("tidragonflysrc", nullptr));
    src_ = element_.get();
    ASSERT_TRUE(src_);
    bus_ = std::make_unique<ti::test::ElementBus>(src_);
  }
  void TearDown() override {
    if (src_)
      gst_element_set_state(src_, GST_STATE_NULL);
    bus_.reset();
    element_.reset();
    std::filesystem::remove(rig_path_);
  }
  std::string bus_error() { return bus_->error(); }
  GstElement* child(const std::string& name) {
    return gst_bin_get_by_name(GST_BIN(src_), name.c_str());
  }
  std::string caps_of(const std::string& capsfilter) {
    GstElement* f = child(capsfilter);
    if (!f)
      return "(no " + capsfilter + ")";
    GstCaps* caps = nullptr;
    g_object_get(f, "caps", &caps, nullptr);
    gst_object_unref(f);
    g_autofree char* text = gst_caps_to_string(caps);
    gst_caps_unref(caps);
    return text;
  }
  std::filesystem::path rig_path_ = temp_path("dragonfly-rig.yaml");
  ti::test::ObjectPtr<GstElement> element_;
  GstElement* src_ = nullptr;  // element_'s
  std::unique_ptr<ti::test::ElementBus> bus_;
};

}  // namespace

TEST_F(DragonflySrc, TheBinIsBuiltFromTheRigWithoutTouchingHardware) {
  g_object_set(src_, "rig", rig_path_.c_str(), "cluster", 2, nullptr);
  ASSERT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_SUCCESS) << bus_error();
  for (int r = 0; r < 4; ++r) {
    GstElement* cam = child(std::string("src_") + kRoles[r]);
    ASSERT_TRUE(cam) << kRoles[r];
    EXPECT_STREQ(GST_OBJECT_NAME(gst_element_get_factory(cam)), "dc1394src");
    gchar* guid = nullptr;
    g_object_get(cam, "guid", &guid, nullptr);
    ASSERT_TRUE(guid);
    EXPECT_EQ(lower(guid), guid_of(2, r)) << kRoles[r];
    g_free(guid);
    gst_object_unref(cam);
    const std::string format = r == 3 ? "RGB" : "GRAY8";
    EXPECT_EQ(caps_of(std::string("size_") + kRoles[r]),
              "video/x-raw, format=(string)" + format + ", width=(int)320, height=(int)240");
  }
  EXPECT_EQ(caps_of("capture_reference"),
            "video/x-raw, format=(string)GRAY8, width=(int)640, height=(int)480, "
            "framerate=(fraction)15/1");
  EXPECT_EQ(caps_of("capture_colour"),
            "video/x-bayer, format=(string)rggb, width=(int)640, height=(int)480, "
            "framerate=(fraction)15/1");
  GstElement* debayer = child("debayer");
  ASSERT_TRUE(debayer);
  EXPECT_STREQ(GST_OBJECT_NAME(gst_element_get_factory(debayer)), "bayer2rgb");
  gst_object_unref(debayer);
  GstElement* mux = child("mux");
  ASSERT_TRUE(mux);
  gchar* rig = nullptr;
  int cluster = -1;
  g_object_get(mux, "rig", &rig, "cluster", &cluster, nullptr);
  EXPECT_EQ(std::string(rig ? rig : ""), rig_path_.string());
  EXPECT_EQ(cluster, 2);
  g_free(rig);
  // The bin's src is the mux's.
  GstPad* ghost = gst_element_get_static_pad(src_, "src");
  GstPad* target = gst_ghost_pad_get_target(GST_GHOST_PAD(ghost));
  GstPad* mux_src = gst_element_get_static_pad(mux, "src");
  EXPECT_EQ(target, mux_src);
  gst_object_unref(mux_src);
  gst_object_unref(target);
  gst_object_unref(ghost);
  gst_object_unref(mux);

  // New settings, new children.
  ASSERT_EQ(gst_element_set_state(src_, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  gst_util_set_object_arg(G_OBJECT(src_), "bayer-pattern", "gbrg");
  gst_util_set_object_arg(G_OBJECT(src_), "framerate", "30/1");
  g_object_set(src_, "cluster", 5, nullptr);
  ASSERT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_SUCCESS);
  EXPECT_EQ(caps_of("capture_colour"),
            "video/x-bayer, format=(string)gbrg, width=(int)640, height=(int)480, "
            "framerate=(fraction)30/1");
  GstElement* third = child("src_third");
  gchar* guid = nullptr;
  g_object_get(third, "guid", &guid, nullptr);
  EXPECT_EQ(lower(guid ? guid : ""), guid_of(5, 2));
  g_free(guid);
  gst_object_unref(third);
  EXPECT_EQ(GST_BIN(src_)->numchildren, 4 * 5 + 1 + 1);  // 5 per camera, bayer2rgb, the mux
}

TEST_F(DragonflySrc, WithoutTheCamerasPausedFailsNamingTheGuidsClusterAndRoles) {
  g_object_set(src_, "rig", rig_path_.c_str(), "cluster", 2, nullptr);
  ASSERT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_SUCCESS);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
  const std::string e = bus_error();
  EXPECT_EQ(e.rfind("cluster 2: IIDC cameras " + guid_of(2, 0) + " (reference), " + guid_of(2, 1) +
                        " (second), " + guid_of(2, 2) + " (third), " + guid_of(2, 3) +
                        " (colour) not found on the IEEE 1394 bus (",
                    0),
            0u)
      << e;
  // It stays in READY, and can be shut down.
  GstState state;
  gst_element_get_state(src_, &state, nullptr, 0);
  EXPECT_EQ(state, GST_STATE_READY);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
}

TEST_F(DragonflySrc, InAPipelineTheErrorReachesTheApplication) {
  const std::string e = ti::test::pipeline_error("tidragonflysrc rig=" + rig_path_.string() +
                                                 " cluster=7 ! ticlusterdemux name=d d.src_ref ! "
                                                 "fakesink");
  EXPECT_NE(e.find("cluster 7: IIDC cameras " + guid_of(7, 0) + " (reference)"), std::string::npos)
      << e;
  EXPECT_NE(e.find("not found on the IEEE 1394 bus"), std::string::npos) << e;
}

TEST_F(DragonflySrc, ARigWithoutGuidsOrWithABadTriggerIsAConfigurationError) {
  const auto studio = temp_path("dragonfly-studio-rig.yaml");
  ti::io::save_rig(ti::studio::make_studio_rig(), studio);
  g_object_set(src_, "rig", studio.c_str(), "cluster", 4, nullptr);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  EXPECT_EQ(bus_error(), studio.string() +
                             ": cluster 4: no IEEE 1394 GUID for the reference, second, "
                             "third and colour cameras in the rig file (a real cluster "
                             "needs the GUID of every camera)");

  ti::core::Rig rig = rig_with_guids();
  rig.clusters[1].guids[3] = "";
  rig.clusters[3].trigger = ti::core::Trigger{9, 0};
  ti::io::save_rig(rig, studio);
  g_object_set(src_, "cluster", 1, nullptr);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  EXPECT_NE(bus_error().find("cluster 1: no IEEE 1394 GUID for the colour camera"),
            std::string::npos);
  g_object_set(src_, "cluster", 3, nullptr);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  EXPECT_NE(bus_error().find("cluster 3: trigger mode 9 is not an IIDC trigger mode"),
            std::string::npos);
  g_object_set(src_, "cluster", 12, nullptr);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  EXPECT_NE(bus_error().find("cluster 12 is not in the rig"), std::string::npos);
  g_object_set(src_, "rig", "/nonexistent/lab.yaml", nullptr);
  EXPECT_EQ(gst_element_set_state(src_, GST_STATE_READY), GST_STATE_CHANGE_FAILURE);
  EXPECT_NE(bus_error().find("/nonexistent/lab.yaml"), std::string::npos);
  std::filesystem::remove(studio);
}
