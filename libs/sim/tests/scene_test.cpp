// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/scene.hpp"

#include <gtest/gtest.h>

namespace ignav::sim {
namespace {

TEST(Scene, TheVolumeFacesTheDeviceAtTheDistanceAsked) {
  Volume ct;
  ct.dimensions = {101, 81, 41};
  ct.spacing_mm = Eigen::Vector3d(0.5, 0.5, 1.0);
  ct.origin_lps_mm = Eigen::Vector3d(-20, 10, 300);
  // The grid's centre: halfway between voxel 0 and voxel (100, 80, 40).
  EXPECT_TRUE(ct.centre_lps_mm().isApprox(Eigen::Vector3d(-20 + 25, 10 + 20, 300 + 20)));
  const Rigid3 T_device_image = volume_facing_device(ct, 750.0);
  EXPECT_TRUE((T_device_image * ct.centre_lps_mm()).isApprox(Eigen::Vector3d(0, 0, 750)));
  // Superior (LPS +z) points back at the device (its -z); anterior (LPS -y) along its +y.
  EXPECT_TRUE((T_device_image.linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((T_device_image.linear() * -Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(T_device_image.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace ignav::sim
