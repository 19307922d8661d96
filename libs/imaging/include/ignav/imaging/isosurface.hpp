// SPDX-License-Identifier: BSD-3-Clause
// The isosurface of a CT at a threshold (VTK's flying edges, behind this plain-data interface), in
// patient space. A large CT is first averaged down in blocks so the surface stays small enough for
// a browser and for surface registration.
#pragma once

#include <cstddef>

#include "ignav/core/mesh.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::imaging {

struct IsosurfaceOptions {
  double threshold = -300.0;          ///< in the volume's units (HU for a CT)
  /// The volume is averaged in blocks of f x f (x f) voxels, with the smallest f that brings it to
  /// at most this many voxels (0: never averaged).
  std::size_t max_voxels = 8'000'000;
};

struct Isosurface {
  Mesh mesh;                 ///< LPS millimetres, triangles wound outward (towards lower values)
  int block_in_plane = 1;    ///< the averaging block along i and j
  int block_through = 1;     ///< along k
  double area_mm2 = 0.0;
};

/// invalid_argument for an empty volume, voxels that do not match its dimensions or a non-finite
/// threshold; not_found when nothing in the volume crosses the threshold.
[[nodiscard]] Result<Isosurface> isosurface(const Volume& volume, const IsosurfaceOptions& options = {});

}  // namespace ignav::imaging
