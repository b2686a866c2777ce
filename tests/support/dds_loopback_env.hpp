#pragma once
// The loopback DDS configuration of the transport tests that use both vendors: Cyclone's
// config/dds/loopback.xml and Fast DDS's config/dds/fastdds-loopback.xml under the source tree
// (TELEOP_SOURCE_DIR), and no other Fast DDS profile file. Include in one source file of a
// test binary: it registers itself as a GoogleTest environment.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "teleop/transport/transport_factory.hpp"

namespace teleop::testing {

class DdsLoopbackEnv : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string src = TELEOP_SOURCE_DIR;
    ASSERT_EQ(setenv("CYCLONEDDS_URI", ("file://" + src + "/config/dds/loopback.xml").c_str(), 1),
              0);
    ASSERT_EQ(setenv(transport::kFastDdsProfilesEnv,
                     (src + "/config/dds/fastdds-loopback.xml").c_str(), 1),
              0);
    ASSERT_EQ(unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE"), 0);
  }
};
inline const auto* const kDdsLoopbackEnv = ::testing::AddGlobalTestEnvironment(new DdsLoopbackEnv);

}  // namespace teleop::testing
