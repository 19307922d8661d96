// SPDX-License-Identifier: BSD-3-Clause
// ITK's ray-cast DRR (the peer of xray::render_drr), behind plain data: ITK 5.2 bundles its own
// Eigen, so its translation unit sees neither ours nor Eigen's headers.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace peers {

/// One ray per pixel from `source` to each pixel's centre, integrated by
/// itk::RayCastInterpolateImageFunction (threshold 0) through the volume `mu` (i fastest), all
/// coordinates in the volume's frame (voxel (0, 0, 0) at the origin, axes along i, j, k, mm).
/// Pixels are split over `threads` threads, each with its own interpolator.
std::vector<float> itk_ray_cast_drr(const float* mu, const std::array<std::size_t, 3>& dimensions, const std::array<double, 3>& spacing,
                                    const std::array<double, 3>& source, const std::array<double, 3>& pixel_origin,
                                    const std::array<double, 3>& u, const std::array<double, 3>& v, const std::array<double, 2>& pixel_mm,
                                    const std::array<int, 2>& size, int threads);

}  // namespace peers
