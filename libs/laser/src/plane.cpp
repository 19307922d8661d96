// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/laser/plane.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <fmt/format.h>

namespace ignav::laser {

namespace {

struct Scatter {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d values = Eigen::Vector3d::Zero();  ///< ascending
  Eigen::Matrix3d vectors = Eigen::Matrix3d::Identity();
  std::size_t n = 0;
};

Scatter scatter_of(std::span<const Eigen::Vector3d> points, const std::vector<bool>* keep) {
  Scatter s;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!keep || (*keep)[i]) s.centroid += points[i], ++s.n;
  s.centroid /= static_cast<double>(std::max<std::size_t>(1, s.n));
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!keep || (*keep)[i]) C += (points[i] - s.centroid) * (points[i] - s.centroid).transpose();
  C /= static_cast<double>(std::max<std::size_t>(1, s.n));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  s.values = eig.eigenvalues();
  s.vectors = eig.eigenvectors();
  return s;
}

}  // namespace

Result<PlaneFit> fit_plane(std::span<const Eigen::Vector3d> points, const PlaneFitOptions& o) {
  if (points.size() < 3) return fail(Errc::invalid_argument, fmt::format("a plane needs at least 3 points, got {}", points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("point {} is not finite", i));
  if (!(o.inlier_mm > 0) || !std::isfinite(o.inlier_mm) || o.iterations < 1 || !(o.min_spread_ratio >= 0))
    return fail(Errc::invalid_argument, "the plane fit's inlier distance must be positive and finite, its iterations at least 1");
  const Scatter all = scatter_of(points, nullptr);
  if (!(all.values(1) > o.min_spread_ratio * all.values(2)))
    return fail(Errc::ill_conditioned, fmt::format("the points lie on a line (their spread {:.3g} mm^2 across it, {:.3g} mm^2 along it): they "
                                                   "do not determine a plane",
                                                   all.values(1), all.values(2)));
  // RANSAC: the triple whose plane holds the most points within inlier_mm.
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  std::size_t best_count = 0;
  Plane best;
  for (int it = 0; it < o.iterations; ++it) {
    const Eigen::Vector3d &a = points[pick(rng)], &b = points[pick(rng)], &c = points[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    const double d = n.dot(a);
    std::size_t count = 0;
    for (const auto& p : points) count += std::abs(n.dot(p) - d) <= o.inlier_mm ? 1 : 0;
    if (count > best_count) best_count = count, best = Plane{n, d};
  }
  if (best_count < 3) return fail(Errc::ill_conditioned, "no plane holds 3 of the points within the inlier distance");
  // Total least squares on the inliers, twice: the second keeps the points within the inlier
  // distance (or 3 RMS) of the first's plane.
  PlaneFit out;
  out.inlier.assign(points.size(), false);
  for (std::size_t i = 0; i < points.size(); ++i) out.inlier[i] = std::abs(best.distance(points[i])) <= o.inlier_mm;
  Scatter s;
  for (int round = 0; round < 2; ++round) {
    s = scatter_of(points, &out.inlier);
    out.plane.normal = s.vectors.col(0);
    out.plane.d_mm = out.plane.normal.dot(s.centroid);
    double ss = 0;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (out.inlier[i]) ss += out.plane.distance(points[i]) * out.plane.distance(points[i]);
    out.rms_mm = std::sqrt(ss / static_cast<double>(s.n));
    const double keep = std::max(o.inlier_mm, 3 * out.rms_mm);
    for (std::size_t i = 0; i < points.size(); ++i) out.inlier[i] = std::abs(out.plane.distance(points[i])) <= keep;
  }
  s = scatter_of(points, &out.inlier);
  out.plane.normal = s.vectors.col(0);
  out.plane.d_mm = out.plane.normal.dot(s.centroid);
  if (out.plane.d_mm < 0) out.plane.normal = -out.plane.normal, out.plane.d_mm = -out.plane.d_mm;
  out.inliers = s.n;
  out.outliers = points.size() - s.n;
  out.spread_mm2 = s.values;
  double ss = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (out.inlier[i]) ss += out.plane.distance(points[i]) * out.plane.distance(points[i]);
  const double n = static_cast<double>(s.n);
  const double variance = ss / std::max(1.0, n - 3);
  out.rms_mm = std::sqrt(ss / n);
  // The normal tilts towards each in-plane direction with variance sigma^2 / (n lambda_i); d, the
  // offset at the origin, moves with the centroid (sigma^2 / n) and with the tilt times the
  // centroid's distance along that direction.
  double worst_tilt = 0, d_var = variance / n;
  for (int k = 1; k <= 2; ++k) {
    const double tilt_var = variance / (n * std::max(1e-300, s.values(k)));
    worst_tilt = std::max(worst_tilt, tilt_var);
    const double lever = s.vectors.col(k).dot(s.centroid);
    d_var += tilt_var * lever * lever;
  }
  out.sigma_normal_deg = std::sqrt(worst_tilt) * 180 / std::numbers::pi;
  out.sigma_d_mm = std::sqrt(d_var);
  return out;
}

}  // namespace ignav::laser
