// SPDX-License-Identifier: BSD-3-Clause
// A model's points found among candidates, without knowing which is which, whether every model
// point was found, or how many candidates are something else: the fiducials of a robot's needle
// holder among the beads found in a CT, say.
//
// Every candidate is paired with every model point; pairs of pairs that keep their distance within
// twice the tolerance are consistent, and the largest mutually consistent set (the maximum clique
// of register_paired_points_robust) is the labelling. It is refined by least squares, each model
// point then taking the nearest candidate within the tolerance (one candidate per model point).
//
// A second labelling is then sought among the pairs the first did not use (a spiral's labelling
// shifted by one bead fits most beads within a millimetre): its matched count and RMS are the
// margin. Labellings are compared by a score that counts both, the mean over the model's points of
// the squared residual, an unmatched point counting as the tolerance squared: counting beads within
// a tolerance alone cannot tell a shifted labelling from the true one. Where the rival explains as
// many points but one, within twice the RMS (or half the tolerance), the match is reported as
// ambiguous (a symmetric model, an evenly beaded helix among them), never as a guess.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration {

struct ModelMatchOptions {
  double tolerance_mm = 0.5;  ///< how far a found point may lie from where the match puts its model point
  std::size_t min_matched = 4;
};

struct Labelling {
  std::size_t matched = 0;
  double rms_mm = 0.0;  ///< over the matched points
  double score_mm2 = 0.0;
};

struct ModelMatch {
  Rigid3 T_candidates_model = Rigid3::Identity();  ///< maps model points onto the candidates' space
  std::vector<int> correspondence;                 ///< per model point, the candidate's index or -1
  std::size_t matched = 0;
  double rms_mm = 0.0;
  double score_mm2 = 0.0;
  std::vector<std::size_t> unmatched_candidates;
  std::vector<std::size_t> unmatched_model;
  Labelling second_best;  ///< matched 0 when no other labelling of 3 or more points exists
  bool ambiguous = false;
  std::vector<std::string> warnings;
};

/// invalid_argument for fewer than 3 model points, non-finite points or a tolerance that is not
/// positive; ill_conditioned for a (nearly) collinear model, or when fewer than min_matched model
/// points are found (the message says how many were).
[[nodiscard]] Result<ModelMatch> match_model(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model,
                                             const ModelMatchOptions& options = {});

}  // namespace ignav::registration
