// The rig's camera roles (core/rig.h); the rig file is tested in tests/io/test_rig_file.cpp.
#include <gtest/gtest.h>

#include "core/rig.h"

using ti::core::CameraRole;

TEST(Rig, RoleNames) {
  for (CameraRole role : ti::core::kCameraRoles)
    EXPECT_EQ(ti::core::role_from_name(ti::core::role_name(role)), role);
  EXPECT_FALSE(ti::core::role_from_name("color").has_value());
}
