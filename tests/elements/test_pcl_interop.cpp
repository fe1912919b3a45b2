// PLY files written by PCL go through `multifilesrc ! tiplydec ! tiplyenc ! multifilesink` and
// come out with the same points and colours, as PCL itself reads them. This is the only test
// translation unit that includes PCL headers.
#include <gst/gst.h>
#include <gtest/gtest.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <filesystem>
#include <random>
#include <string>

namespace fs = std::filesystem;

namespace {

pcl::PointCloud<pcl::PointXYZRGB> pcl_cloud(std::size_t n) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> pos(-1.5f, 1.5f);
  pcl::PointCloud<pcl::PointXYZRGB> c;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZRGB p;
    p.x = pos(rng);
    p.y = pos(rng) + 1.0f;
    p.z = pos(rng);
    p.r = static_cast<std::uint8_t>(rng());
    p.g = static_cast<std::uint8_t>(rng());
    p.b = static_cast<std::uint8_t>(rng());
    c.push_back(p);
  }
  return c;
}

pcl::PointCloud<pcl::PointXYZRGB> load(const fs::path& path) {
  pcl::PointCloud<pcl::PointXYZRGB> c;
  EXPECT_EQ(pcl::io::loadPLYFile(path.string(), c), 0) << path;
  return c;
}

void expect_same(const pcl::PointCloud<pcl::PointXYZRGB>& a,
                 const pcl::PointCloud<pcl::PointXYZRGB>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto &p = a[i], &q = b[i];
    if (p.x != q.x || p.y != q.y || p.z != q.z || p.r != q.r || p.g != q.g || p.b != q.b)
      ++bad;
  }
  EXPECT_EQ(bad, 0u) << what << ": points that differ";
}

// Runs a gst-launch style description to EOS; returns the error text or "".
std::string run(const std::string& description) {
  GError* err = nullptr;
  GstElement* pipeline = gst_parse_launch(description.c_str(), &err);
  if (!pipeline) {
    std::string m = err ? err->message : "parse failed";
    g_clear_error(&err);
    return m;
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus* bus = gst_element_get_bus(pipeline);
  GstMessage* msg = gst_bus_timed_pop_filtered(
      bus, 60 * GST_SECOND, (GstMessageType)(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  std::string result = msg ? "" : "timeout";
  if (msg && GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR) {
    GError* e = nullptr;
    gst_message_parse_error(msg, &e, nullptr);
    result = e->message;
    g_error_free(e);
  }
  if (msg)
    gst_message_unref(msg);
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  return result;
}

class PclInterop : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ti-pcl-" + std::to_string(::getpid()) + "-" + GetParam());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_P(PclInterop, PclFilesDecodeAndReencodeToTheSamePoints) {
  const auto original = pcl_cloud(2000);
  ASSERT_EQ(pcl::io::savePLYFileASCII((dir_ / "in00000.ply").string(), original), 0);
  ASSERT_EQ(pcl::io::savePLYFileBinary((dir_ / "in00001.ply").string(), original), 0);
  const std::string desc =
      "multifilesrc location=" + (dir_ / "in%05d.ply").string() +
      " stop-index=1 caps=application/x-ply ! tiplydec ! tiplyenc format=" + GetParam() +
      " ! multifilesink location=" + (dir_ / "out%05d.ply").string();
  ASSERT_EQ(run(desc), "");
  // PCL's ASCII writer may round; compare with what PCL reads back from its own file.
  expect_same(load(dir_ / "out00000.ply"), load(dir_ / "in00000.ply"), "from PCL ASCII");
  expect_same(load(dir_ / "out00001.ply"), original, "from PCL binary");
  EXPECT_FALSE(fs::exists(dir_ / "out00002.ply"));
}

INSTANTIATE_TEST_SUITE_P(EveryOutputFormat, PclInterop,
                         ::testing::Values("ascii", "binary-little-endian", "binary-big-endian"));

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
