// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/volume.hpp"

namespace ignav {

Affine3 Volume::T_lps_ijk() const {
  Affine3 T = Affine3::Identity();
  T.linear() = direction * spacing_mm.asDiagonal();
  T.translation() = origin_lps_mm;
  return T;
}

}  // namespace ignav
