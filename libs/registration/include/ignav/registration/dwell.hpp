// SPDX-License-Identifier: BSD-3-Clause
// Landmark capture from a continuous pointer recording: the periods where the tip stood still
// (within a radius, for a while) are found, averaged, and handed out in time order.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::registration {

struct DwellOptions {
  double radius_mm = 2.0;     ///< every sample of a dwell lies this close to the dwell's mean
  double min_duration_s = 1.0;
};

struct Dwell {
  Eigen::Vector3d mean_mm = Eigen::Vector3d::Zero();
  double start_s = 0.0;
  double end_s = 0.0;
  std::size_t samples = 0;
  double rms_spread_mm = 0.0;  ///< of the samples about the mean (tremor, tracker noise)
};

/// Dwells in a tip trajectory (positions with increasing timestamps), in time order, none
/// overlapping. invalid_argument for mismatched sizes, non-finite values, timestamps that go
/// back, or a non-positive radius or duration.
[[nodiscard]] Result<std::vector<Dwell>> find_dwells(std::span<const Eigen::Vector3d> tip_mm, std::span<const double> t_s,
                                                     const DwellOptions& options = {});

}  // namespace ignav::registration
