// SPDX-License-Identifier: BSD-3-Clause
// Closed surface meshes of simple solids, triangles oriented outward: the parts simulated
// components and test scenes are built from.
#pragma once

#include <span>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/mesh.hpp"

namespace ignav::sim {

/// The axis-aligned box [min, max] (12 triangles).
[[nodiscard]] Mesh box_mesh(const Eigen::Vector3d& min, const Eigen::Vector3d& max);

/// A sphere of `rings` bands of latitude and `segments` of longitude (poles on the z axis).
[[nodiscard]] Mesh sphere_mesh(const Eigen::Vector3d& centre, double radius, int rings = 24, int segments = 48);

/// A tube about the z axis, from z = 0 (its tip) to z = length_mm, outer and inner radii (inner 0:
/// a solid cylinder); with teeth > 0 its tip is cut into that many saw teeth tooth_mm deep (their
/// points at z = 0).
struct TubeShape {
  double outer_radius_mm = 3.0;
  double inner_radius_mm = 1.5;
  double length_mm = 100.0;
  int teeth = 0;
  double tooth_mm = 2.0;
  int segments = 48;
};
[[nodiscard]] Mesh tube_mesh(const TubeShape& shape);

/// A prism: the outline (counter-clockwise about +z, a simple polygon) from z0 to z1, its caps
/// the given triangles of outline indices (counter-clockwise too).
[[nodiscard]] Mesh prism_mesh(std::span<const Eigen::Vector2d> outline, std::span<const std::array<std::uint32_t, 3>> cap, double z0, double z1);

/// The parts in one mesh (their points and triangles side by side; overlapping parts count twice in a path length).
[[nodiscard]] Mesh merged(std::span<const Mesh> parts);

}  // namespace ignav::sim
