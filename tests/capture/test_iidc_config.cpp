// GUIDs and trigger settings of a real cluster, and the missing-camera message.
#include <gtest/gtest.h>

#include <string>

#include "capture/iidc_config.h"
#include "core/error.h"
#include "core/rig.h"

using ti::capture::format_guid;
using ti::capture::iidc_cluster;
using ti::capture::missing_cameras;
using ti::capture::parse_guid;

namespace {

ti::core::Cluster cluster_with_guids() {
  ti::core::Cluster c;
  c.id = 3;
  c.guids = {"00b09d0100a1b2c3", "00B09D0100A1B2C4", "0x00b09d0100a1b2c5", "b09d0100a1b2c6"};
  return c;
}

std::string error_of(const ti::core::Cluster& c) {
  try {
    iidc_cluster(c);
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(IidcConfig, GuidsAreHexadecimal) {
  EXPECT_EQ(parse_guid("00b09d0100a1b2c3"), 0x00b09d0100a1b2c3u);
  EXPECT_EQ(parse_guid("00B09D0100A1B2C3"), 0x00b09d0100a1b2c3u);
  EXPECT_EQ(parse_guid("0x1f"), 0x1fu);
  EXPECT_EQ(parse_guid("ffffffffffffffff"), 0xffffffffffffffffu);
  EXPECT_FALSE(parse_guid(""));
  EXPECT_FALSE(parse_guid("0x"));
  EXPECT_FALSE(parse_guid("1ffffffffffffffff"));  // 17 digits
  EXPECT_FALSE(parse_guid("00b09d01 00a1b2c3"));
  EXPECT_FALSE(parse_guid("g0"));
  EXPECT_EQ(format_guid(0x00b09d0100a1b2c3u), "00b09d0100a1b2c3");
  EXPECT_EQ(format_guid(0x1fu), "000000000000001f");
}

TEST(IidcConfig, EveryCameraNeedsAGuid) {
  const ti::capture::IidcCluster ok = iidc_cluster(cluster_with_guids());
  EXPECT_EQ(ok.id, 3);
  EXPECT_EQ(ok.guids[1], 0x00b09d0100a1b2c4u);
  EXPECT_EQ(ok.guids[3], 0x00b09d0100a1b2c6u);

  ti::core::Cluster c = cluster_with_guids();
  c.guids[0] = "";
  c.guids[3] = "";
  EXPECT_EQ(error_of(c),
            "cluster 3: no IEEE 1394 GUID for the reference and colour cameras in the rig file (a "
            "real cluster needs the GUID of every camera)");
  c = cluster_with_guids();
  c.guids[2] = "camera-3";
  EXPECT_NE(error_of(c).find("the third camera's GUID 'camera-3' is not an IEEE 1394 GUID"),
            std::string::npos)
      << error_of(c);
  c = cluster_with_guids();
  c.guids[2] = "00b09d0100a1b2c4";
  EXPECT_EQ(error_of(c),
            "cluster 3: the second and third cameras have the same GUID "
            "00b09d0100a1b2c4");
}

TEST(IidcConfig, TriggerModesLibdc1394CanSet) {
  ti::core::Cluster c = cluster_with_guids();
  for (int mode : {0, 1, 5, 14, 15}) {
    c.trigger = ti::core::Trigger{mode, 1};
    EXPECT_EQ(error_of(c), "") << mode;
  }
  c.trigger = ti::core::Trigger{7, 0};
  EXPECT_EQ(error_of(c),
            "cluster 3: trigger mode 7 is not an IIDC trigger mode (0 to 5, 14 or 15)");
}

TEST(IidcConfig, MissingCamerasAreNamedWithTheirRole) {
  const ti::capture::IidcCluster c = iidc_cluster(cluster_with_guids());
  EXPECT_EQ(missing_cameras(c, {0x00b09d0100a1b2c3u, 0x00b09d0100a1b2c4u, 0x00b09d0100a1b2c5u,
                                0x00b09d0100a1b2c6u, 0x42u}),
            "");
  EXPECT_EQ(missing_cameras(c, {0x00b09d0100a1b2c4u, 0x00b09d0100a1b2c5u, 0x00b09d0100a1b2c6u}),
            "cluster 3: IIDC camera 00b09d0100a1b2c3 (reference) not found on the IEEE 1394 bus "
            "(3 cameras found: 00b09d0100a1b2c4, 00b09d0100a1b2c5, 00b09d0100a1b2c6)");
  EXPECT_EQ(missing_cameras(c, {0x00b09d0100a1b2c3u, 0x00b09d0100a1b2c4u}),
            "cluster 3: IIDC cameras 00b09d0100a1b2c5 (third), 00b09d0100a1b2c6 (colour) not found "
            "on the IEEE 1394 bus (2 cameras found: 00b09d0100a1b2c3, 00b09d0100a1b2c4)");
  const std::string none = missing_cameras(c, {});
  EXPECT_EQ(none.rfind("cluster 3: IIDC cameras 00b09d0100a1b2c3 (reference), ", 0), 0u) << none;
  EXPECT_NE(none.find("(0 cameras found)"), std::string::npos) << none;
  const std::string broken = missing_cameras(c, {0x00b09d0100a1b2c3u}, "no driver");
  EXPECT_NE(broken.find("00b09d0100a1b2c3 (reference)"), std::string::npos) << broken;
  EXPECT_NE(broken.find("(the bus cannot be read: no driver)"), std::string::npos) << broken;
}
