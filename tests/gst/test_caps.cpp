#include <gst/gst.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "gst/calibration_string.h"
#include "gst/caps.h"
#include "gst/media_types.h"

using ti::core::CameraRole;

namespace {

ti::core::Camera awkward_camera(int k) {
  ti::core::Camera c;
  c.width = 320;
  c.height = 240;
  c.intrinsics = {1.0 / 3.0 + 250 + k, 250.1, 159.5 + 1e-13, 0.1 + 0.2 + 119};
  c.distortion = {-0.2771, 1e-300, 5e-324, -0.0, 0.1};
  c.extrinsics.rotation =
      Eigen::AngleAxisd(2.0 * k + 0.3, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  c.extrinsics.translation_m = {-1.7320508075688772, 1.6, 2.0 / 7.0};
  return c;
}

// Every double of the camera, compared bit for bit (so that -0 and +0 differ).
bool same_bits(const ti::core::Camera& a, const ti::core::Camera& b) {
  auto bits = [](const ti::core::Camera& c) {
    std::vector<double> v = {c.intrinsics.fx, c.intrinsics.fy, c.intrinsics.cx, c.intrinsics.cy};
    for (double d : c.distortion.coefficients())
      v.push_back(d);
    v.insert(v.end(), c.extrinsics.rotation.data(), c.extrinsics.rotation.data() + 9);
    v.insert(v.end(), c.extrinsics.translation_m.data(), c.extrinsics.translation_m.data() + 3);
    return v;
  };
  const auto va = bits(a), vb = bits(b);
  return a.width == b.width && a.height == b.height &&
         std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)) == 0;
}

ti::gst::ClusterStreamInfo cluster_info() {
  ti::gst::ClusterStreamInfo info;
  info.width = 320;
  info.height = 240;
  info.framerate = {15, 1};
  info.cluster.id = 11;
  for (CameraRole role : ti::core::kCameraRoles)
    info.cluster.camera(role) = awkward_camera(static_cast<int>(role));
  return info;
}

std::string parse_error(const std::string& caps_text) {
  GstCaps* caps = gst_caps_from_string(caps_text.c_str());
  if (!caps)
    return "(unparsable caps)";
  std::string err = "(accepted)";
  try {
    ti::gst::parse_cluster_caps(caps);
  } catch (const ti::core::Error& e) {
    err = e.what();
  }
  gst_caps_unref(caps);
  return err;
}

}  // namespace

TEST(CalibrationString, RoundTripsBitExactly) {
  for (int k = 0; k < 4; ++k) {
    const ti::core::Camera c = awkward_camera(k);
    const std::string text = ti::gst::format_calibration(c);
    EXPECT_EQ(text.rfind("model=pinhole-radtan;size=320x240;K=", 0), 0u) << text;
    EXPECT_TRUE(same_bits(ti::gst::parse_calibration(text), c)) << text;
  }
}

TEST(CalibrationString, RejectsBrokenText) {
  auto err = [](const std::string& s) {
    try {
      ti::gst::parse_calibration(s);
    } catch (const ti::core::Error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string good = ti::gst::format_calibration(awkward_camera(0));
  EXPECT_EQ(err(good), "(accepted)");
  EXPECT_EQ(err(good.substr(0, good.find(";t="))), "calibration: missing field 't'");
  EXPECT_EQ(err(good + ";t=1,2,3"), "calibration: duplicate field 't'");
  EXPECT_EQ(err(good + ";q=1"), "calibration: unknown field 'q'");
  std::string misspelt = good;
  misspelt.replace(misspelt.find(";K="), 3, ";k=");
  EXPECT_EQ(err(misspelt), "calibration: unknown field 'k'");
  ti::core::Camera nan_cam = awkward_camera(1);
  nan_cam.distortion.k2 = NAN;
  EXPECT_THROW(ti::gst::format_calibration(nan_cam), ti::core::Error);
  std::string s = good;
  s.replace(s.find("pinhole-radtan"), 14, "fisheye");
  EXPECT_EQ(err(s),
            "calibration field 'model': unknown camera model 'fisheye' (expected pinhole-radtan)");
  s = good;
  s.replace(s.find(";D="), 3, ";D=1,");
  EXPECT_EQ(err(s), "calibration field 'D': expected 5 numbers, found 6");
  s = good;
  s.replace(s.find(";R=") + 3, 1, "9");
  EXPECT_EQ(err(s), "calibration field 'R': not a rotation matrix");
  s = good;
  s.replace(s.find(";t=") + 3, 0, "nan,");
  s.erase(s.rfind(','));
  EXPECT_EQ(err(s), "calibration field 't': 'nan' is not a finite number");
}

TEST(ClusterCaps, TheWorkspaceIsOptionalAndRoundTrips) {
  auto info = cluster_info();
  GstCaps* plain = ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, info);
  EXPECT_FALSE(ti::gst::parse_cluster_caps(plain).workspace);
  gst_caps_unref(plain);
  info.workspace = ti::core::Workspace{{-1, 0, -1}, {1, 2.5, 1}};
  GstCaps* caps = ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, info);
  EXPECT_STREQ(gst_structure_get_string(gst_caps_get_structure(caps, 0), "workspace"),
               "-1,0,-1,1,2.5,1");
  EXPECT_EQ(ti::gst::parse_cluster_caps(caps).workspace, info.workspace);
  gst_structure_set(gst_caps_get_structure(caps, 0), "workspace", G_TYPE_STRING, "1,1,1,0,2,2",
                    nullptr);
  try {
    ti::gst::parse_cluster_caps(caps);
    ADD_FAILURE() << "an empty workspace was accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_STREQ(e.what(),
                 "caps field 'workspace': workspace '1,1,1,0,2,2': min must be below max on "
                 "every axis");
  }
  gst_caps_unref(caps);
}

// Found by fuzz_calibration: the field had 9 significant digits, so a workspace changed on its
// way through the caps, and one thinner than that read back empty and was refused.
TEST(ClusterCaps, TheWorkspaceRoundTripsBitExactly) {
  const ti::core::Workspace thin{{-13333333333333336.0, 0.1, 1.0},
                                 {-13333333333333334.0, 0.1 + 1e-15, 1.0000000001}};
  const std::string text = ti::gst::format_workspace(thin);
  EXPECT_EQ(text, "-13333333333333336,0.1,1,-13333333333333334,0.100000000000001,1.0000000001");
  EXPECT_EQ(ti::gst::parse_workspace(text), thin);
}

TEST(ClusterCaps, RoundTripThroughCapsStringIsExact) {
  const auto info = cluster_info();
  for (const char* type :
       {ti::gst::kClusterMediaType, ti::gst::kRgbdMediaType, ti::gst::kRgbdRlezMediaType}) {
    GstCaps* caps = ti::gst::make_cluster_caps(type, info);
    gchar* text = gst_caps_to_string(caps);
    GstCaps* back = gst_caps_from_string(text);
    ASSERT_NE(back, nullptr) << text;
    EXPECT_TRUE(gst_caps_is_equal(caps, back));
    const auto parsed = ti::gst::parse_cluster_caps(back);
    EXPECT_EQ(parsed.width, 320);
    EXPECT_EQ(parsed.height, 240);
    EXPECT_EQ(parsed.framerate, (ti::gst::Framerate{15, 1}));
    EXPECT_EQ(parsed.cluster.id, info.cluster.id);
    for (int r = 0; r < ti::core::kCamerasPerCluster; ++r)
      EXPECT_TRUE(same_bits(parsed.cluster.cameras[r], info.cluster.cameras[r])) << r;
    // Template caps accept what we make.
    GstCaps* templ = gst_caps_from_string(
        std::string(type) == ti::gst::kClusterMediaType ? ti::gst::kClusterTemplateCaps
        : std::string(type) == ti::gst::kRgbdMediaType  ? ti::gst::kRgbdTemplateCaps
                                                        : ti::gst::kRgbdRlezTemplateCaps);
    EXPECT_TRUE(gst_caps_is_subset(caps, templ));
    gst_caps_unref(templ);
    gst_caps_unref(back);
    g_free(text);
    gst_caps_unref(caps);
  }
}

TEST(ClusterCaps, BrokenCapsNameTheField) {
  GstCaps* caps = ti::gst::make_cluster_caps(ti::gst::kClusterMediaType, cluster_info());
  gchar* t = gst_caps_to_string(caps);
  const std::string good = t;
  g_free(t);
  gst_caps_unref(caps);
  EXPECT_EQ(parse_error(good), "(accepted)");
  EXPECT_EQ(parse_error("video/x-ti-cluster, width=320, height=240, cluster=1"),
            "caps field 'calib-reference': missing");
  EXPECT_EQ(parse_error("video/x-ti-cluster, width=320, height=240"),
            "caps field 'cluster': missing");
  EXPECT_EQ(parse_error("video/x-ti-cluster, width=(string)a, height=240, cluster=1"),
            "caps field 'width': expected an int");
  EXPECT_EQ(
      parse_error("video/x-ti-cluster, width=320, height=240, cluster=1, calib-reference=(int)3"),
      "caps field 'calib-reference': expected a string");
  std::string other_size = good;
  other_size.replace(other_size.find("width=(int)320"), 14, "width=(int)640");
  EXPECT_EQ(parse_error(other_size),
            "caps field 'calib-reference': calibrated for 320x240 but the stream is 640x240");
  EXPECT_EQ(parse_error("video/x-ti-cluster, width=[1, 5], height=240, cluster=1"),
            "caps: not fixed");
}

// What tirgbdenc / tirgbddec do to caps: the other media type with every field, filtered.
TEST(ClusterCaps, RenamedCapsKeepEveryFieldAndHonourTheFilter) {
  g_autoptr(GstCaps) rgbd = ti::gst::make_cluster_caps(ti::gst::kRgbdMediaType, cluster_info());
  g_autoptr(GstCaps) rlez = ti::gst::cluster_caps_as(rgbd, ti::gst::kRgbdRlezMediaType, nullptr);
  g_autoptr(GstCaps) expected =
      ti::gst::make_cluster_caps(ti::gst::kRgbdRlezMediaType, cluster_info());
  EXPECT_TRUE(gst_caps_is_equal(rlez, expected));
  g_autoptr(GstCaps) back = ti::gst::cluster_caps_as(rlez, ti::gst::kRgbdMediaType, nullptr);
  EXPECT_TRUE(gst_caps_is_equal(back, rgbd));
  // Several structures and a filter: only what the filter allows, in the filter's order.
  g_autoptr(GstCaps) ranges =
      gst_caps_from_string("video/x-ti-rgbd, width=[1, 100]; video/x-ti-rgbd, width=640");
  g_autoptr(GstCaps) filter = gst_caps_from_string("video/x-ti-rgbd-rlez, width=640");
  g_autoptr(GstCaps) filtered =
      ti::gst::cluster_caps_as(ranges, ti::gst::kRgbdRlezMediaType, filter);
  g_autoptr(GstCaps) want = gst_caps_from_string("video/x-ti-rgbd-rlez, width=640");
  EXPECT_TRUE(gst_caps_is_equal(filtered, want));
}

TEST(FramedCaps, FramerateIsOptional) {
  GstCaps* caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, {30000, 1001});
  EXPECT_EQ(ti::gst::parse_framerate(caps), (ti::gst::Framerate{30000, 1001}));
  GstCaps* templ = gst_caps_from_string(ti::gst::kCloudTemplateCaps);
  EXPECT_TRUE(gst_caps_is_subset(caps, templ));
  gst_caps_unref(templ);
  gst_caps_unref(caps);
  caps = gst_caps_new_empty_simple(ti::gst::kSkelMediaType);
  EXPECT_EQ(ti::gst::parse_framerate(caps), (ti::gst::Framerate{0, 1}));
  gst_caps_unref(caps);
  caps = gst_caps_from_string("application/x-ti-cloud, framerate=(string)fast");
  EXPECT_THROW(ti::gst::parse_framerate(caps), ti::core::Error);
  gst_caps_unref(caps);
}

// The cloud's `views`: calibration strings in an array, read back exactly; absent means none; an
// empty list removes the field; a malformed element is refused with its position.
TEST(CloudViews, RoundTripAndErrors) {
  GstCaps* caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, {15, 1});
  EXPECT_TRUE(ti::gst::parse_cloud_views(caps).empty());
  const std::vector<ti::core::Camera> cameras = {awkward_camera(0), awkward_camera(1)};
  ti::gst::set_cloud_views(caps, cameras);
  const std::vector<ti::core::Camera> back = ti::gst::parse_cloud_views(caps);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(same_bits(back[0], cameras[0]));
  EXPECT_TRUE(same_bits(back[1], cameras[1]));
  GstCaps* templ = gst_caps_from_string(ti::gst::kCloudTemplateCaps);
  EXPECT_TRUE(gst_caps_is_subset(caps, templ));
  gst_caps_unref(templ);
  // Through the caps' text form too (as gst-launch and the logs show them).
  g_autofree char* text = gst_caps_to_string(caps);
  GstCaps* parsed = gst_caps_from_string(text);
  ASSERT_TRUE(parsed);
  EXPECT_EQ(ti::gst::parse_cloud_views(parsed).size(), 2u);
  gst_caps_unref(parsed);
  ti::gst::set_cloud_views(caps, {});
  EXPECT_FALSE(gst_structure_has_field(gst_caps_get_structure(caps, 0), "views"));
  gst_caps_unref(caps);

  caps = gst_caps_from_string("application/x-ti-cloud, views=(string)camera");
  EXPECT_THROW(ti::gst::parse_cloud_views(caps), ti::core::Error);
  gst_caps_unref(caps);
  caps = gst_caps_from_string("application/x-ti-cloud, views=(string)<\"model=pinhole-radtan\">");
  try {
    ti::gst::parse_cloud_views(caps);
    ADD_FAILURE() << "a truncated calibration was accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'views', element 0"), std::string::npos) << e.what();
  }
  gst_caps_unref(caps);
}

// A fused cloud's `views`: each cluster's reference camera, by cluster id, equal ids as given.
TEST(CloudViews, ClustersGiveTheirReferenceCamerasById) {
  std::vector<ti::core::Cluster> clusters(3);
  const int ids[] = {7, 2, 7};
  for (int i = 0; i < 3; ++i) {
    clusters[i].id = ids[i];
    for (CameraRole role : ti::core::kCameraRoles)
      clusters[i].camera(role) = awkward_camera(10 * i + static_cast<int>(role));
  }
  GstCaps* caps = ti::gst::make_framed_caps(ti::gst::kCloudMediaType, {15, 1});
  ti::gst::set_cluster_views(caps, clusters);
  const std::vector<ti::core::Camera> views = ti::gst::parse_cloud_views(caps);
  ASSERT_EQ(views.size(), 3u);
  EXPECT_TRUE(same_bits(views[0], clusters[1].camera(CameraRole::kReference)));
  EXPECT_TRUE(same_bits(views[1], clusters[0].camera(CameraRole::kReference)));
  EXPECT_TRUE(same_bits(views[2], clusters[2].camera(CameraRole::kReference)));
  ti::gst::set_cluster_views(caps, {});
  EXPECT_FALSE(gst_structure_has_field(gst_caps_get_structure(caps, 0), "views"));
  gst_caps_unref(caps);
}

TEST(QueryCaps, APreferredSizeComesFirstThenAnyAndTheFilterOrderRules) {
  GstCaps* caps = ti::gst::prefer_size(
      gst_caps_from_string(
          "video/x-raw, format=(string)GRAY8, width=(int)[1, 65535], height=(int)[1, 65535]"),
      320, 240);
  ASSERT_EQ(gst_caps_get_size(caps), 2u);
  int w = 0, h = 0;
  const GstStructure* first = gst_caps_get_structure(caps, 0);
  EXPECT_TRUE(gst_structure_get_int(first, "width", &w) &&
              gst_structure_get_int(first, "height", &h));
  EXPECT_EQ(w, 320);
  EXPECT_EQ(h, 240);
  EXPECT_STREQ(gst_structure_get_string(first, "format"), "GRAY8");
  EXPECT_EQ(gst_structure_get_field_type(gst_caps_get_structure(caps, 1), "width"),
            GST_TYPE_INT_RANGE);
  // Without a filter, the caps themselves; with one, in the filter's order.
  EXPECT_EQ(ti::gst::filtered(caps, nullptr), caps);
  GstCaps* filter = gst_caps_from_string(
      "video/x-raw, width=(int)640, height=(int)480; video/x-raw, width=(int)320, height=(int)240");
  GstCaps* result = ti::gst::filtered(caps, filter);
  ASSERT_EQ(gst_caps_get_size(result), 2u);
  EXPECT_TRUE(gst_structure_get_int(gst_caps_get_structure(result, 0), "width", &w));
  EXPECT_EQ(w, 640);
  gst_caps_unref(result);
  gst_caps_unref(filter);
}
