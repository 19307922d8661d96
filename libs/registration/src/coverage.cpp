// SPDX-License-Identifier: BSD-3-Clause
// The one translation unit that sees Open3D.
#include "ignav/registration/coverage.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>

#include <algorithm>
#include <cmath>

namespace ignav::registration {

Result<Coverage> tracing_coverage(std::span<const Eigen::Vector3d> points, double model_area_mm2,
                                  const CoverageOptions& options) {
  if (points.size() < 10)
    return fail(Errc::invalid_argument,
                fmt::format("a coverage estimate needs at least 10 traced points, got {}", points.size()));
  if (!(model_area_mm2 > 0) || !std::isfinite(model_area_mm2)) {
    return fail(Errc::invalid_argument,
                fmt::format("model area {} mm^2: expected a positive, finite value", model_area_mm2));
  }
  if (options.radii_per_spacing.empty()) return fail(Errc::invalid_argument, "coverage: no ball radii given");
  for (double r : options.radii_per_spacing) {
    if (!(r > 0) || !std::isfinite(r))
      return fail(Errc::invalid_argument, fmt::format("coverage: ball radius {} (per spacing) must be positive", r));
  }
  // Open3D reports through its own logger and exceptions: silenced here, errors returned.
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  try {
    open3d::geometry::PointCloud cloud;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("traced point {} is NaN or Inf", i));
      cloud.points_.push_back(points[i]);
    }
    // The tracing's typical spacing: median distance to the nearest other point.
    open3d::geometry::KDTreeFlann tree(cloud);
    std::vector<double> nearest;
    std::vector<int> index;
    std::vector<double> d2;
    for (const auto& p : cloud.points_) {
      if (tree.SearchKNN(p, 2, index, d2) == 2) nearest.push_back(std::sqrt(d2[1]));
    }
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
    const double spacing = nearest.empty() ? 0.0 : nearest[nearest.size() / 2];
    if (!(spacing > 1e-9))
      return fail(Errc::ill_conditioned, "the traced points (nearly) coincide; there is no surface to measure");
    cloud.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(12));
    try {
      cloud.OrientNormalsConsistentTangentPlane(12);
    } catch (const std::exception&) {
      // Qhull refuses exactly coplanar, regular input: orient towards a viewpoint far off the
      // patch along its thinnest direction instead.
      const auto [mean, covariance] = cloud.ComputeMeanAndCovariance();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
      cloud.OrientNormalsTowardsCameraLocation(mean + 1e6 * eig.eigenvectors().col(0));
    }
    std::vector<double> radii;
    for (double r : options.radii_per_spacing) radii.push_back(r * spacing);
    const auto mesh = open3d::geometry::TriangleMesh::CreateFromPointCloudBallPivoting(cloud, radii);
    Coverage out;
    out.spacing_mm = spacing;
    out.triangles = mesh ? mesh->triangles_.size() : 0;
    out.traced_area_mm2 = mesh ? mesh->GetSurfaceArea() : 0.0;
    out.fraction = out.traced_area_mm2 / model_area_mm2;
    return out;
  } catch (const std::exception& e) {
    return fail(Errc::ill_conditioned, fmt::format("surface reconstruction from the tracing failed: {}", e.what()));
  }
}

Result<double> estimate_cloud_area_mm2(std::span<const Eigen::Vector3d> points, std::size_t max_points) {
  if (points.size() > max_points && max_points >= 10) {
    // Every k-th point: the cloud's density kept, in linear time.
    const std::size_t stride = (points.size() + max_points - 1) / max_points;
    std::vector<Eigen::Vector3d> spread;
    for (std::size_t i = 0; i < points.size(); i += stride) spread.push_back(points[i]);
    auto c = tracing_coverage(spread, 1.0);
    if (!c) return std::unexpected(c.error());
    return c->traced_area_mm2;
  }
  auto c = tracing_coverage(points, 1.0);
  if (!c) return std::unexpected(c.error());
  return c->traced_area_mm2;
}

}  // namespace ignav::registration
