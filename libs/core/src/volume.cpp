// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/volume.hpp"

namespace ignav {

Affine3 Volume::T_lps_ijk() const {
  Affine3 T = Affine3::Identity();
  T.linear() = direction * spacing_mm.asDiagonal();
  T.translation() = origin_lps_mm;
  return T;
}

Eigen::Vector3d Volume::centre_lps_mm() const {
  const Eigen::Vector3d last(static_cast<double>(dimensions[0]), static_cast<double>(dimensions[1]), static_cast<double>(dimensions[2]));
  return T_lps_ijk() * (0.5 * (last - Eigen::Vector3d::Ones()));
}

}  // namespace ignav
