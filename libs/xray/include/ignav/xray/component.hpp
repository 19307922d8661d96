// SPDX-License-Identifier: BSD-3-Clause
// A known component (a drill guide, a screw, an implant) seen by the C-arm: a closed surface mesh of
// one material. Its radiograph is, per detector pixel, mu times the length of the ray from the
// source to the pixel's centre that lies inside the mesh. The length comes from the ray's
// crossings with the triangles: each crossing where the ray leaves the solid adds its distance
// from the source, each where it enters subtracts it, which for a closed mesh sums to the length
// inside, however often the ray goes in and out. The triangles are projected onto the detector and
// filled pixel by pixel (a pixel's centre on an edge shared by two triangles counts for exactly
// one of them), so the cost is the triangles' projected area, not rays times triangles.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/mesh.hpp"
#include "ignav/core/result.hpp"
#include "ignav/xray/registration.hpp"

namespace ignav::xray {

/// A component checked once for many renderings: its triangles' orientation made outward.
struct Component {
  Mesh mesh;                    ///< in the component's frame (mm), triangles oriented outward
  double mu_per_mm = 0.18;      ///< titanium at a C-arm's effective energy (about 60 keV)
  double volume_mm3 = 0.0;
};

/// invalid_argument, naming what is wrong: no triangles, a vertex index out of range, non-finite
/// points, a non-positive or non-finite mu, an edge that is not shared by exactly two triangles
/// (a mesh that is not closed, naming the edge and its vertices), triangles whose orientation
/// disagrees across an edge, a mesh that encloses no volume. An inward-oriented mesh is flipped.
[[nodiscard]] Result<Component> make_component(Mesh mesh, double mu_per_mm = 0.18);

struct ComponentRenderOptions {
  /// Only these pixels: first column, first row, columns, rows (the rest of the image is 0).
  std::optional<std::array<int, 4>> roi;
};

/// mu times the path length through the component at T_carm_component, per pixel of the view.
/// invalid_argument for a view check_view refuses, a non-finite pose, a ROI outside the image, or
/// a component that reaches the source's plane or behind it.
[[nodiscard]] Result<Radiograph> render_component(const Component& component, const CarmView& view, const Rigid3& T_carm_component,
                                                  const ComponentRenderOptions& options = {});

// Known-component registration: the component's pose T_carm_component that makes the radiographs'
// model, the patient's DRR (fixed, from the patient's registration) plus the component's
// projection, most like the radiographs, over all views at once; the same coarse-to-fine search as
// the patient's, compared only within the component's neighbourhood in each image (its projection
// at the level's start, widened by the level's search range), where the two models differ.
struct ComponentRegistrationOptions {
  Metric metric = Metric::gradient_correlation;
  std::vector<int> levels{4, 2, 1};  ///< the pyramid's factors, coarse to fine; the first is the global stage
  double search_mm = 10.0;           ///< the global stage's spread, per axis
  double search_deg = 10.0;
  double narrowing = 4.0;
  int evaluations_per_level = 600;
  int global_restarts = 2;
  std::uint32_t seed = 1;
  std::function<void(const SearchProgress&)> progress;  ///< after each CMA-ES run (registration.hpp)
  std::function<bool()> stop;                           ///< asked before each run; true: Errc::cancelled
};

struct ComponentRegistrationResult {
  Rigid3 T_carm_component = Rigid3::Identity();
  double similarity = 0.0;  ///< the mean over the views, at the finest level, within the neighbourhoods
  std::vector<double> similarity_per_view;
  int evaluations = 0;      ///< renderings of all views together
  double seconds = 0.0;
};

/// `backgrounds`: per view, what else the radiograph shows (the patient's DRR at its registered
/// pose), full size; empty: nothing. invalid_argument for no views, images or backgrounds whose
/// sizes are not their views', bad levels or ranges; ill_conditioned when the component projects
/// onto no view at the start, or has left every view at the end.
[[nodiscard]] Result<ComponentRegistrationResult> register_component(const Component& component, std::span<const XrayView> views,
                                                                     std::span<const Radiograph> backgrounds, const Rigid3& T_start,
                                                                     const ComponentRegistrationOptions& options = {});

/// A start for register_component without one: the component's pose from what the radiographs
/// show beyond the backgrounds. Per view, the residual (radiograph minus background), where it
/// stands out of its noise in one blob (the heaviest, 8-connected), gives the component's projected centre and the second
/// moments of its projection; the centres' rays meet (least squares) at the component's centroid,
/// and the moments, each the 3D covariance of the component's volume seen through that view's
/// local projection, give that covariance's axes, matched to the mesh's own. Of the four rotations
/// that match the axes, the one whose radiographs are most like the images (GC, in the residuals'
/// neighbourhoods) is returned. invalid_argument as register_component; ill_conditioned when fewer
/// than two views show the component whole (a blob that reaches the image's border is cut off), the views determine the covariance poorly (two views about one
/// axis, or parallel), or the mesh's own axes are not distinct (a sphere has no orientation).
[[nodiscard]] Result<Rigid3> locate_component(const Component& component, std::span<const XrayView> views, std::span<const Radiograph> backgrounds);

}  // namespace ignav::xray
