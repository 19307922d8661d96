// SPDX-License-Identifier: BSD-3-Clause
// How much of an organ a touch tracing covers, as in the touch-based registration study: a surface
// is reconstructed from the traced points by ball pivoting (Bernardini et al. 1999, here Open3D's
// implementation), and its area is compared with the model's. Registration of a tracing that
// covers too little of the surface is unreliable however small its RMS; the caller gates on the
// fraction (the study's threshold: 28 %).
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::registration {

struct CoverageOptions {
  /// Ball radii as multiples of the tracing's typical spacing (the median distance from each point
  /// to its nearest neighbour): small balls follow the surface, larger ones close the gaps between
  /// passes of the stylus.
  std::vector<double> radii_per_spacing{1.0, 2.0, 4.0};
};

struct Coverage {
  double traced_area_mm2 = 0.0;  ///< area of the surface reconstructed from the tracing
  double fraction = 0.0;         ///< traced area / model area
  std::size_t triangles = 0;
  double spacing_mm = 0.0;       ///< median nearest-neighbour distance of the tracing
};

/// invalid_argument for fewer than 10 points, non-finite points, a model area that is not
/// positive or no radii; ill_conditioned when the points are all (nearly) coincident.
[[nodiscard]] Result<Coverage> tracing_coverage(std::span<const Eigen::Vector3d> points, double model_area_mm2,
                                                const CoverageOptions& options = {});

/// The area of the surface a point cloud samples, reconstructed as tracing_coverage reconstructs a
/// tracing's (the model's side of the coverage gate when the model is a point cloud). Clouds of
/// more than max_points are thinned to every k-th point first. Errors as tracing_coverage's.
[[nodiscard]] Result<double> estimate_cloud_area_mm2(std::span<const Eigen::Vector3d> points, std::size_t max_points = 20000);

}  // namespace ignav::registration
