// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/scene.hpp"

#include <numbers>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {

Rigid3 volume_facing_device(const Volume& volume, double distance_mm) {
  Rigid3 T_device_image = Rigid3::Identity();
  T_device_image.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0));  // a half turn about x
  T_device_image.translation() = Eigen::Vector3d(0, 0, distance_mm) - T_device_image.linear() * volume.centre_lps_mm();
  return T_device_image;
}

}  // namespace ignav::sim
