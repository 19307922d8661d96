// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/mesh.hpp"

#include <Eigen/Geometry>

namespace ignav {

Bounds bounds(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return {};
  Bounds b{points.front(), points.front()};
  for (const Eigen::Vector3d& p : points) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

double surface_area_mm2(const Mesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.points[t[0]];
    area += 0.5 * (mesh.points[t[1]] - a).cross(mesh.points[t[2]] - a).norm();
  }
  return area;
}

double signed_volume_mm3(const Mesh& mesh) {
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    volume += mesh.points[t[0]].dot(mesh.points[t[1]].cross(mesh.points[t[2]])) / 6.0;
  }
  return volume;
}

}  // namespace ignav
