// SPDX-License-Identifier: BSD-3-Clause
// A scalar 3D image with exact patient geometry. Plain data: io reads and writes it, sim makes it,
// imaging works on it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/scalar_type.hpp"

namespace ignav {

struct Volume {
  std::array<std::size_t, 3> dimensions{0, 0, 0};  ///< voxels along i, j, k
  Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();
  Eigen::Vector3d origin_lps_mm = Eigen::Vector3d::Zero();    ///< centre of voxel (0, 0, 0), LPS
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();    ///< columns: i, j, k axes in LPS
  std::vector<float> voxels;                                  ///< i fastest, then j, then k
  ScalarType stored_type = ScalarType::float32;

  [[nodiscard]] std::size_t voxel_count() const { return dimensions[0] * dimensions[1] * dimensions[2]; }
  [[nodiscard]] std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
    return i + dimensions[0] * (j + dimensions[1] * k);
  }
  [[nodiscard]] float at(std::size_t i, std::size_t j, std::size_t k) const { return voxels[index(i, j, k)]; }

  /// Voxel index (continuous) -> LPS millimetres: origin + direction * diag(spacing) * ijk.
  [[nodiscard]] Affine3 T_lps_ijk() const;
  /// The grid's centre (halfway between its first and last voxel centres), LPS millimetres.
  [[nodiscard]] Eigen::Vector3d centre_lps_mm() const;
};

}  // namespace ignav
