// SPDX-License-Identifier: BSD-3-Clause
// A plane through 3D points, fitted robustly: RANSAC on triples (inliers within a distance), then
// total least squares on the inliers (the normal is the scatter's least eigenvector), with the
// fit's RMS and the uncertainty of its normal and offset from the residuals. Points p on the
// plane satisfy normal . p = d_mm, the normal a unit vector (its sign: d_mm >= 0, the plane's side
// facing the origin, the camera, when the points are in a camera's frame).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::laser {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d_mm = 0;
  [[nodiscard]] double distance(const Eigen::Vector3d& p) const { return normal.dot(p) - d_mm; }
};

struct PlaneFitOptions {
  double inlier_mm = 0.5;   ///< RANSAC's distance; the final fit keeps the points within it (or 3 RMS, the larger)
  int iterations = 500;
  std::uint32_t seed = 1;
  /// The points' spread across their widest direction and the next, below which they are a line
  /// (or a point), not a plane: the second eigenvalue of their scatter over the first.
  double min_spread_ratio = 1e-6;
};

struct PlaneFit {
  Plane plane;
  double rms_mm = 0;              ///< of the inliers' distances
  std::size_t inliers = 0;
  std::size_t outliers = 0;
  /// One sigma: the normal's angle (degrees, the larger of its two directions) and d (mm), from the
  /// residuals' variance and the inliers' spread (a small-error first order estimate).
  double sigma_normal_deg = 0;
  double sigma_d_mm = 0;
  std::vector<bool> inlier;       ///< per input point
  /// The scatter's eigenvalues over the inliers, smallest first (mm^2): the plane's thickness, then its two extents.
  Eigen::Vector3d spread_mm2 = Eigen::Vector3d::Zero();
};

/// invalid_argument for fewer than 3 points, non-finite points or options; ill_conditioned when
/// the points lie on a line (their spread's second eigenvalue below min_spread_ratio of the first,
/// naming both) or no triple finds 3 inliers.
[[nodiscard]] Result<PlaneFit> fit_plane(std::span<const Eigen::Vector3d> points, const PlaneFitOptions& options = {});

}  // namespace ignav::laser
