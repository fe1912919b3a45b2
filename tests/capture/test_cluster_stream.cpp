// stream_cluster(): the cluster of a rig that a cluster stream carries, and the errors that name
// the rig file and the cluster.
#include <gtest/gtest.h>

#include <array>
#include <string>

#include "capture/cluster_stream.h"
#include "common/error_of.h"
#include "core/rig.h"

using ti::capture::stream_cluster;

namespace {

ti::core::Cluster cluster(int id, int width, int height) {
  ti::core::Cluster c;
  c.id = id;
  for (ti::core::Camera& cam : c.cameras) {
    cam.width = width;
    cam.height = height;
  }
  c.cameras[1].intrinsics.fx = 400 + id;  // something of the calibration to recognise
  c.guids = {"00b09d0100a1b2c3", "00b09d0100a1b2c4", "00b09d0100a1b2c5", "00b09d0100a1b2c6"};
  c.trigger = ti::core::Trigger{14, 3};
  return c;
}

}  // namespace

TEST(ClusterStream, TheClusterWithoutItsHardwareSettings) {
  ti::core::Rig rig;
  rig.clusters = {cluster(0, 320, 240), cluster(3, 320, 240)};
  const ti::core::Cluster c = stream_cluster(rig, 3, "rig.yaml");
  EXPECT_EQ(c.id, 3);
  EXPECT_EQ(c.cameras, rig.clusters[1].cameras);
  EXPECT_EQ(c.guids, (std::array<std::string, 4>{}));
  EXPECT_FALSE(c.trigger);
}

TEST(ClusterStream, AnUnknownClusterIsNamedWithThoseTheRigHas) {
  ti::core::Rig rig;
  rig.clusters = {cluster(0, 320, 240), cluster(3, 320, 240)};
  EXPECT_EQ(ti::test::error_of([&] { stream_cluster(rig, 5, "rig.yaml"); }),
            "rig.yaml: cluster 5 is not in the rig (its clusters: 0, 3)");
}

TEST(ClusterStream, CamerasOfDifferentSizesAreAnError) {
  ti::core::Rig rig;
  rig.clusters = {cluster(2, 320, 240)};
  rig.clusters[0].cameras[3].width = 640;
  rig.clusters[0].cameras[3].height = 480;
  EXPECT_EQ(ti::test::error_of([&] { stream_cluster(rig, 2, "rig.yaml"); }),
            "rig.yaml: cluster 2: a cluster stream has one image size, but the reference camera "
            "is calibrated for 320x240 and the colour camera for 640x480");
}
