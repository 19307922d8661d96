// SPDX-License-Identifier: BSD-3-Clause
// Surface registration by the iterative closest point algorithm (Besl and McKay 1992;
// point-to-plane after Chen and Medioni 1992), with trimming of the worst pairs (Chetverikov et
// al. 2002) for traced points that stray off the surface. Closest points come from a k-d tree
// (nanoflann) over a dense sampling of the model's surface; the correspondence search runs on
// all cores (TBB).
//
// Also the preparation of a touch-traced point set: thinning so that no two points are closer
// than a spacing.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/mesh.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration {

/// What a SurfaceModel was built from, and so what its distances measure.
enum class ModelKind {
  mesh,         ///< a triangle mesh's surface, densely sampled, each sample with its face's normal
  point_cloud,  ///< the points as given (a scan, Go-ICP's demo data): distances to the points
};

/// The model surface as points (with normals where known), searchable for the closest point.
class SurfaceModel {
 public:
  /// Samples every triangle of the mesh so that no part of the surface is further than about
  /// spacing_mm from a sample (vertices included), each sample with its face's normal. A mesh
  /// without triangles (a PLY or VTK of points, x y z text read as a mesh) is a point cloud: its
  /// points as they are, with the file's normals if every point has one (else none, and ICP on it
  /// is point-to-point). invalid_argument for a mesh without points, non-finite points or normals
  /// of the wrong count, a non-positive spacing, or a point cloud of fewer than 10 points.
  [[nodiscard]] static Result<SurfaceModel> from_mesh(const Mesh& mesh, double spacing_mm = 0.5);
  /// A point cloud model; normals empty (none) or one per point.
  [[nodiscard]] static Result<SurfaceModel> from_points(std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector3d> normals = {});
  [[nodiscard]] ModelKind kind() const;
  /// Every sample has a normal (a mesh's, or a point cloud's given ones): point-to-plane works.
  [[nodiscard]] bool has_normals() const;
  [[nodiscard]] std::size_t size() const;
  /// Index of the sample nearest p, and its squared distance.
  std::pair<std::size_t, double> nearest(const Eigen::Vector3d& p) const;
  /// The same, faster when sample `hint` is already close to p (e.g. p's match a moment ago).
  std::pair<std::size_t, double> nearest(const Eigen::Vector3d& p, std::size_t hint) const;
  [[nodiscard]] const Eigen::Vector3d& point(std::size_t i) const;
  [[nodiscard]] const Eigen::Vector3d& normal(std::size_t i) const;  ///< zero where the sample has none
  /// The mesh's area; for a point cloud 0 (unknown; estimate_cloud_area_mm2 in coverage.hpp
  /// reconstructs one).
  [[nodiscard]] double surface_area_mm2() const;

 private:
  struct Impl;
  explicit SurfaceModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

enum class IcpMetric { point_to_point, point_to_plane };

struct IcpOptions {
  IcpMetric metric = IcpMetric::point_to_plane;
  Rigid3 initial = Rigid3::Identity();  ///< T_model_points to start from
  int max_iterations = 100;
  double tolerance_mm = 1e-4;            ///< stop when the RMS changes less than this
  double trim_fraction = 1.0;            ///< keep this fraction of the closest pairs each iteration (0.5..1)
  double max_distance_mm = 1e9;          ///< pairs further apart are not used
};

struct IcpResult {
  Rigid3 T_model_points = Rigid3::Identity();  ///< maps the points into model space
  /// The metric used: point-to-plane asked of a model without normals runs point-to-point.
  IcpMetric metric = IcpMetric::point_to_plane;
  double rms_mm = 0.0;                          ///< over the pairs used in the last iteration
  double inlier_fraction = 0.0;                 ///< pairs used / points
  int iterations = 0;
  bool converged = false;                       ///< the RMS settled before max_iterations
  std::vector<double> rms_history_mm;           ///< per iteration
};

/// invalid_argument for fewer than 6 points, non-finite points or bad options; ill_conditioned when
/// the pairs left cannot fix a rigid transform (fewer than 6, or all in a line).
[[nodiscard]] Result<IcpResult> icp(const SurfaceModel& model, std::span<const Eigen::Vector3d> points, const IcpOptions& options = {});

/// `count` of the points spread over them by farthest-point sampling (deterministic: it starts
/// from the first point); all of them when there are no more than `count`.
[[nodiscard]] std::vector<Eigen::Vector3d> farthest_point_sample(std::span<const Eigen::Vector3d> points, std::size_t count);

/// Points thinned in order: a point is kept when no kept point lies within spacing_mm.
/// invalid_argument for a non-positive spacing or a non-finite point.
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> downsample(std::span<const Eigen::Vector3d> points, double spacing_mm);

}  // namespace ignav::registration
