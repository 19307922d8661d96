// SPDX-License-Identifier: BSD-3-Clause
// Globally optimal rigid registration of traced points to a model surface: Go-ICP, written from
// Yang, Li, Campbell and Jia, "Go-ICP: A Globally Optimal Solution to 3D ICP Point-Set
// Registration" (IEEE TPAMI 2016). It needs no initial alignment.
//
// The error is the (trimmed) sum of squared closest-point distances. Branch and bound searches
// the rotations, as angle-axis vectors in the cube [-pi, pi]^3, and for each rotation cube the
// translations, in a cube around the model:
//  - over a rotation cube of half-side s, a point x moves by at most 2 sin(min(sqrt(3) s / 2, pi/2)) |x|
//    from where the cube's centre rotation puts it; over a translation cube of half-side s, by at
//    most sqrt(3) s. Each closest-point distance, less those two radii (not below zero), bounds the
//    cube's error from below; the error at the centre bounds it from above;
//  - an inner branch and bound over translations gives each rotation cube its bounds, an outer one
//    over rotations keeps the cubes whose lower bound is below the best error found;
//  - whenever the upper bound improves, ICP from there improves it further, so most cubes are
//    discarded early;
//  - trimming: the error is over the closest (1 - outlier_fraction) of the points, for tracings
//    that stray off the surface.
// Closest-point distances come from a distance field over the model, built once per model: a grid
// whose cells each hold the surface sample nearest their centre (an exact Euclidean distance
// transform of the sampled surface, then each cell's choice checked against its neighbours'), and
// a point's distance is to that sample's disk, the surface there taken as flat. Near the surface
// this is the surface's own distance to 0.1 mm RMS (kidney, 1 mm cells; at worst 0.25 mm within
// 1 mm of the surface), so the error, the
// bounds and the proof are about the surface and not about the grid. The bounds assume the field
// changes no faster than the distance it measures, which holds to that accuracy. The result is
// polished by point-to-plane ICP on the exact surface.
// Rotation cubes are split until a point moves by under a quarter cell over one, or until all
// their poses lie within basin_mm of the best pose: what stays open there is reported
// (unresolved_cubes, unresolved_within_mm), not hidden.
// The outer search goes in rounds: the few rotation cubes with the lowest bounds are split and
// their children's inner searches run in parallel (TBB, as many threads as the caller's arena
// allows), then are taken in order. The result, the counts and the proof are the same on any
// number of threads; only the time changes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/registration/icp.hpp"

namespace ignav::registration {

/// Distance to the model surface at any point, from a grid: built once per model.
class DistanceField {
 public:
  /// A grid of cells of cell_mm (0: the model's longest side / 100) over the model's bounding box
  /// grown by margin_fraction of its longest side on every side. invalid_argument for a bad size
  /// or more than 4e8 cells.
  [[nodiscard]] static Result<DistanceField> build(const SurfaceModel& model, double cell_mm = 0.0, double margin_fraction = 0.5);
  /// Distance (mm) from p to the model surface near p: to the disk (centre, normal, radius
  /// disk_mm()) of the sample nearest p's cell. Within a few cells of the surface this is the
  /// surface's own distance to within the disks' flatness (0.1 mm RMS within 4 mm of a kidney, at
  /// worst 0.8 mm where it curves); further out it lies between the distance to the cell's sample
  /// less a disk radius and the distance to that sample.
  [[nodiscard]] float distance(const Eigen::Vector3d& p) const;
  /// The distance and the index of the model sample nearest p's cell (a closest-point transform).
  [[nodiscard]] std::pair<float, std::uint32_t> lookup(const Eigen::Vector3d& p) const;
  [[nodiscard]] double cell_mm() const;
  [[nodiscard]] double disk_mm() const;
  /// A model sample as the field measures it: position, unit normal (zero if it has none), radius.
  struct Disk {
    float x, y, z, nx, ny, nz, radius;
  };
  /// The grid itself, for inner loops: cell (x, y, z) at origin + cell_mm (x, y, z), index
  /// x + nx (y + ny z), holds the index of its nearest sample's disk.
  struct Grid {
    const std::uint32_t* nearest;
    const Disk* disks;
    Eigen::Vector3d origin;
    double cell_mm;
    int nx, ny, nz;
  };
  [[nodiscard]] Grid grid() const;
  [[nodiscard]] Eigen::Vector3d lower() const;  ///< the model's bounding box
  [[nodiscard]] Eigen::Vector3d upper() const;

 private:
  struct Impl;
  explicit DistanceField(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

struct GoIcpOptions {
  double outlier_fraction = 0.1;  ///< points left out of the error as outliers (0 .. 0.5)
  /// Stop when the best error found and the lowest bound left differ by less than this per kept
  /// point, in mm^2 (the paper's MSE threshold). Bounds are never below zero, so a pose whose
  /// error is already below the tolerance stops the search at once: the tolerance must be well
  /// below the error a correct pose has for the stop to prove anything. A tracing with 0.3 mm
  /// noise fits its true pose with a trimmed error of about 0.04-0.06 mm^2 per point; the default
  /// proves that no pose fits it with less than half that.
  /// 0: the paper's own setting, tolerance_normalized on points scaled into [-1, 1]^3, i.e.
  /// tolerance_normalized * R^2 with R half the longest side of the model's bounding box
  /// (2.8 mm^2 for a kidney 106 mm long: fast, but far above a 0.3 mm tracing's own error).
  double tolerance_mm2 = 0.02;
  double tolerance_normalized = 0.001;
  /// The bounds are computed on this many of the points, spread over the tracing (farthest-point
  /// sampling); the final polish uses them all.
  std::size_t search_points = 50;
  /// A rotation cube's children start from the translation cubes it left open, up to this many
  /// (0: every inner search starts from the whole domain, as in the paper).
  std::size_t max_open_translations = 2048;
  /// Rotation cubes all of whose poses (with the translations still open) move every search point
  /// by at most this much (mm) from where the best pose puts it are not split further: the proof
  /// leaves the answer's own neighbourhood unresolved (0: split them down to the finest cubes, as
  /// everywhere else). Splitting there only tiles poses the bounds cannot tell from the answer.
  /// A rotation cube whose rotation alone keeps the points within it searches its translations to
  /// the end, so that the box around those left open is tight enough for the test.
  double basin_mm = 5.0;
  double time_limit_s = 30.0;  ///< then the best found so far is returned, with optimal = false
  /// Called now and then with the fraction of rotation space settled (0..1); return false to stop.
  std::function<bool(double)> progress;
};

struct GoIcpResult {
  Rigid3 T_model_points = Rigid3::Identity();  ///< maps the points into model space
  double rms_mm = 0.0;                          ///< trimmed RMS distance after the final polish (exact surface)
  double inlier_fraction = 0.0;
  double upper_bound_mm2 = 0.0;                 ///< best trimmed sum of squared distances (field)
  double lower_bound_mm2 = 0.0;                 ///< lowest bound left when the search stopped
  /// The bounds met within the tolerance (false when the time limit or the progress callback
  /// stopped the search), except in the unresolved cubes: no pose that moves some search point
  /// further than unresolved_within_mm from where the answer puts it fits better than
  /// upper_bound_mm2 less the tolerance.
  bool optimal = false;
  /// Rotation cubes split as far as the search goes (a point moves by under a quarter cell over
  /// one) whose bound stayed below the best less the tolerance: there the bounds' slack is larger
  /// than the differences between poses, so the search cannot tell those poses from the answer.
  std::size_t unresolved_cubes = 0;
  double unresolved_within_mm = 0.0;  ///< how far the poses of those cubes move a search point from the answer's, at most
  std::size_t rotation_cubes = 0;               ///< cubes bounded in the outer search
  std::size_t translation_cubes = 0;            ///< cubes bounded in all inner searches
  int icp_runs = 0;                             ///< local refinements started from improved bounds
  double seconds = 0.0;
  double seconds_to_best = 0.0;                 ///< when the pose finally returned was found (the rest proves it)
  double tolerance_mm2 = 0.0;                   ///< the optimality gap per kept point that was used
};

/// invalid_argument for fewer than 6 points, non-finite points or bad options. The distance field
/// must have been built from `model`.
[[nodiscard]] Result<GoIcpResult> go_icp(const SurfaceModel& model, const DistanceField& field, std::span<const Eigen::Vector3d> points,
                                         const GoIcpOptions& options = {});

}  // namespace ignav::registration
