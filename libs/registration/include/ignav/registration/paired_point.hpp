// SPDX-License-Identifier: BSD-3-Clause
// Paired-point rigid registration and its error analysis.
//
// The least-squares rotation between corresponding point sets by SVD of their weighted
// cross-covariance (Arun, Huang and Blostein 1987; Horn 1987; Umeyama 1991 for the reflection
// fix: a reflection is never returned, even for coplanar or noisy points). Along with the
// transform come the fiducial registration error (FRE: RMS of the residuals), each fiducial's
// residual, and each fiducial's leave-one-out error (registered without it, how far it lands),
// which, unlike FRE, behaves like a target error.
//
// Error prediction follows Fitzpatrick, West and Maurer (IEEE TMI 1998): with N fiducials and a
// fiducial localisation error FLE (RMS over the three axes, isotropic),
//   <FLE^2> ~ <FRE^2> / (1 - 2/N),
//   <TRE^2(r)> ~ (<FLE^2> / N) (1 + 1/3 sum_k d_k^2 / f_k^2),
// where d_k is the target's distance from the k-th principal axis of the fiducial configuration and
// f_k the RMS distance of the fiducials from that axis. FRE and TRE are uncorrelated: a small FRE
// does not mean a small TRE.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration {

struct PairedPointRegistration {
  Rigid3 T_fixed_moving = Rigid3::Identity();  ///< maps moving points onto fixed ones
  double fre_mm = 0.0;                          ///< RMS of the residuals (weighted when weights are given)
  std::vector<double> residuals_mm;             ///< |T p_moving_i - p_fixed_i|
  std::vector<double> leave_one_out_mm;         ///< per fiducial, registered without it (empty below 4 points)
  double fle_estimate_mm = 0.0;                 ///< sqrt(<FRE^2> / (1 - 2/N)); 0 with 3 points (no information)
  /// Principal moments of the fixed fiducials about their centroid, largest first (mm^2): how far
  /// from collinear (second) and from coplanar (third) the configuration is.
  Eigen::Vector3d principal_moments_mm2 = Eigen::Vector3d::Zero();
  std::vector<std::string> warnings;            ///< nearly degenerate geometry, too few fiducials
};

/// invalid_argument for fewer than 3 pairs, mismatched sizes, NaN/Inf, or negative/zero-sum weights;
/// ill_conditioned when the fixed or the moving points are (nearly) collinear or coincident, so
/// that a rotation is not determined.
[[nodiscard]] Result<PairedPointRegistration> register_paired_points(std::span<const Eigen::Vector3d> fixed,
                                                                     std::span<const Eigen::Vector3d> moving,
                                                                     std::span<const double> weights = {});

/// The weighted least-squares rigid fit alone (no checks, no analysis), for inner loops such as
/// ICP's: T minimising sum w_i |T m_i - f_i|^2, never a reflection. Sizes must match (>= 3) and
/// weights be empty or one per pair; degenerate input gives an arbitrary rotation about the line.
[[nodiscard]] Rigid3 fit_rigid(std::span<const Eigen::Vector3d> fixed, std::span<const Eigen::Vector3d> moving,
                               std::span<const double> weights = {});

/// Fitzpatrick-West-Maurer prediction of the RMS TRE (mm) at each target, for fiducials `fixed`
/// (the space the targets are in) and an RMS FLE. invalid_argument for fewer than 3 fiducials or
/// a non-finite input.
[[nodiscard]] Result<std::vector<double>> predict_tre_mm(std::span<const Eigen::Vector3d> fixed,
                                                         std::span<const Eigen::Vector3d> targets, double fle_mm);

}  // namespace ignav::registration
