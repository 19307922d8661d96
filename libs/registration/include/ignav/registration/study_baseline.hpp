// SPDX-License-Identifier: BSD-3-Clause
// The robot needle-placement study's own way from detected beads to a registration, kept as the
// baseline that match_model is measured against (ignav eval needle-robot prints both):
//  1. outliers: while the candidates spread wider than the model (their largest pairwise distance
//     beyond the model's, plus a tolerance), drop the one with the largest mean distance to the
//     others;
//  2. labels: the candidates and the model each sorted along their principal axis (the direction
//     of largest spread), and paired in that order;
//  3. paired-point registration on those pairs.
// Its flaws, which the study itself named for the second step: the principal axis has no sign, so
// the order may come out reversed (the one chosen here is the one that fits better, as the study
// would have to), and one bead missing or one extra candidate shifts every label after it; the
// first step keeps a distractor that lies within the holder's extent.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration {

/// Step 1: the indices of the candidates kept, in their order.
[[nodiscard]] std::vector<std::size_t> drop_outliers_by_extent(std::span<const Eigen::Vector3d> candidates, double model_extent_mm,
                                                               double tolerance_mm);

struct BaselineMatch {
  Rigid3 T_candidates_model = Rigid3::Identity();
  std::vector<int> correspondence;  ///< per model point, the candidate's index (into the input) or -1
  std::size_t kept = 0;             ///< candidates left after step 1
  double rms_mm = 0.0;
};

/// All three steps. ill_conditioned when fewer than 3 candidates are left or the model is
/// degenerate; where more candidates are kept than the model has points, the extra ones at the
/// end of the order go unpaired, and where fewer, the model's last points do.
[[nodiscard]] Result<BaselineMatch> principal_axis_match(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model,
                                                         double tolerance_mm = 0.5);

}  // namespace ignav::registration
