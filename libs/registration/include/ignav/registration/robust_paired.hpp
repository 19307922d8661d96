// SPDX-License-Identifier: BSD-3-Clause
// Paired-point registration when some pairs are wrong: putative correspondences (fiducials found
// automatically in a CT and on a robot, say) of which only some are true.
//
// Every true pair lands within `noise_bound_mm` of where the transform puts it, so two true pairs
// keep their distance, |f_i - f_j| = s |m_i - m_j| within 2 bounds. That test needs no transform:
//  1. with `estimate_scale`, the scale is the value that the most pairs of pairs agree on (each
//     pair of pairs allows an interval of scales; the interval overlap with the most votes wins);
//  2. pairs that keep their distances with each other form a consistency graph, and its maximum
//     clique is the largest mutually consistent set (exact branch and bound, greedy-colouring bounds);
//  3. the clique is registered by least squares (Umeyama, with scale when asked), and the inliers
//     are the pairs within 3 bounds of that fit, which is then refitted on them.
// The idea of pruning by pairwise invariants and a maximum clique is the one in Yang, Shi and
// Carlone, "TEASER: Fast and Certifiable Point Cloud Registration" (T-RO 2021); written from the paper.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration {

struct RobustPairedOptions {
  double noise_bound_mm = 1.0;  ///< how far a true pair may land from the fit (per point, max)
  bool estimate_scale = false;  ///< fixed = s R moving + t, as between images of unknown spacing
};

struct RobustPairedRegistration {
  double scale = 1.0;
  Rigid3 T_fixed_moving = Rigid3::Identity();  ///< rotation and translation; fixed = scale R m + t
  std::vector<std::size_t> inliers;            ///< indices of the pairs taken as true, ascending
  double inlier_rms_mm = 0.0;                  ///< RMS residual over the inliers
  std::size_t clique_size = 0;                 ///< the largest mutually consistent set
};

/// invalid_argument for mismatched sizes, fewer than 3 pairs, non-finite points or a bound that is
/// not positive; ill_conditioned when no 3 pairs are mutually consistent, or when the consistent
/// pairs are (nearly) collinear.
[[nodiscard]] Result<RobustPairedRegistration> register_paired_points_robust(std::span<const Eigen::Vector3d> fixed,
                                                                             std::span<const Eigen::Vector3d> moving,
                                                                             const RobustPairedOptions& options = {});

}  // namespace ignav::registration
