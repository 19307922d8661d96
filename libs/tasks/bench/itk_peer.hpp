// SPDX-License-Identifier: BSD-3-Clause
// ITK's chain for metal beads (the peer of imaging::detect_beads), behind plain data: ITK 5.2
// bundles its own Eigen, so its translation unit sees neither ours nor Eigen's headers.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace peers {

/// Binary threshold at `threshold_hu`, connected components (26-connected), relabelled keeping
/// components of min_voxels..max_voxels, and each component's centroid (ITK's shape label map), in
/// voxel index units; on one thread.
std::vector<std::array<double, 3>> itk_bead_centroids(const float* voxels, const std::array<std::size_t, 3>& dimensions,
                                                     const std::array<double, 3>& spacing, float threshold_hu, std::size_t min_voxels,
                                                     std::size_t max_voxels);

}  // namespace peers
