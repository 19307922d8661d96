// SPDX-License-Identifier: BSD-3-Clause
// `ignav detect fiducials`: a needle holder's beads found in a CT and matched to its model, as a
// report (JSON): beads_lps_mm (every accepted candidate), matched, correspondence (per model point
// the index into beads_lps_mm, or -1), T_image_model (row-major 4x4, model mm to image LPS mm),
// rms_mm, second_best {rms_mm, matched}, ambiguous, warnings, detection (thresholds, counts of
// what was refused and why), seconds.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/imaging/beads.hpp"
#include "ignav/registration/model_match.hpp"

namespace ignav::tasks {

struct DetectFiducialsOptions {
  std::filesystem::path ct;
  std::filesystem::path model;  ///< x y z text or Slicer markups, in the holder's frame (mm)
  imaging::BeadDetectionOptions detection;  ///< roi_margin_mm is set from the model's extent when 0
  double tolerance_mm = 0.5;    ///< how far a bead may lie from where the match puts its model point
  std::size_t min_matched = 4;
};

/// The holder found in a CT: its beads, their match to the model, and what to warn of.
struct HolderFound {
  imaging::BeadDetection detection;
  imaging::BeadDetectionOptions used;  ///< the options as applied (the margin set from the model)
  registration::ModelMatch match;      ///< T_candidates_model is T_image_model
  /// The match's warnings, and where model points the match places outside the scanned volume
  /// went unfound (the holder partly outside the scan).
  std::vector<std::string> warnings;
  std::size_t outside_volume = 0;      ///< unmatched model points that the pose puts outside the grid
  double seconds = 0.0;
};

/// Detection and matching on a CT in memory; the errors as detect_fiducials's, without file names.
[[nodiscard]] Result<HolderFound> find_holder(const Volume& ct, std::span<const Eigen::Vector3d> model, const DetectFiducialsOptions& options);

/// The report of detect_fiducials (keys above), `read_seconds` and `seconds` left to the caller.
[[nodiscard]] nlohmann::json holder_report(const HolderFound& found, std::size_t model_points);

/// not_found when the CT holds no metal; ill_conditioned for a degenerate model or too few beads
/// matched; the io errors of the files, naming them.
[[nodiscard]] Result<nlohmann::json> detect_fiducials(const DetectFiducialsOptions& options);

}  // namespace ignav::tasks
