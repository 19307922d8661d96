// SPDX-License-Identifier: BSD-3-Clause
// `ignav detect fiducials`: a needle holder's beads found in a CT and matched to its model, as a
// report (JSON): beads_lps_mm (every accepted candidate), matched, correspondence (per model point
// the index into beads_lps_mm, or -1), T_image_model (row-major 4x4, model mm to image LPS mm),
// rms_mm, second_best {rms_mm, matched}, ambiguous, warnings, detection (thresholds, counts of
// what was refused and why), seconds.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/imaging/beads.hpp"

namespace ignav::tasks {

struct DetectFiducialsOptions {
  std::filesystem::path ct;
  std::filesystem::path model;  ///< x y z text or Slicer markups, in the holder's frame (mm)
  imaging::BeadDetectionOptions detection;  ///< roi_margin_mm is set from the model's extent when 0
  double tolerance_mm = 0.5;    ///< how far a bead may lie from where the match puts its model point
  std::size_t min_matched = 4;
};

/// not_found when the CT holds no metal; ill_conditioned for a degenerate model or too few beads
/// matched; the io errors of the files, naming them.
[[nodiscard]] Result<nlohmann::json> detect_fiducials(const DetectFiducialsOptions& options);

}  // namespace ignav::tasks
