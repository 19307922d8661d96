// SPDX-License-Identifier: BSD-3-Clause
// A surface mesh or point cloud (plain data), with measures used by info and registration.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ignav {

struct PointScalars {
  std::string name;
  std::vector<double> values;  ///< one per point
};

/// Points in millimetres (the frame is the file's: usually LPS patient space or a model frame).
/// Polygons are kept as triangles (fan-triangulated on read); polylines as point index lists.
/// A mesh without triangles is a point cloud.
struct Mesh {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::vector<std::uint32_t>> lines;
  std::vector<Eigen::Vector3d> normals;  ///< per point; empty or points.size()
  std::vector<PointScalars> point_scalars;

  [[nodiscard]] std::size_t cell_count() const { return triangles.size() + lines.size(); }
};

struct Bounds {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

/// Axis-aligned bounds of the points (zeros for an empty mesh).
[[nodiscard]] Bounds bounds(const std::vector<Eigen::Vector3d>& points);
/// Total triangle area in mm^2.
[[nodiscard]] double surface_area_mm2(const Mesh& mesh);
/// Signed enclosed volume in mm^3 (divergence theorem); positive when normals point outward.
[[nodiscard]] double signed_volume_mm3(const Mesh& mesh);

}  // namespace ignav
