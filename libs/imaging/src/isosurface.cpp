// SPDX-License-Identifier: BSD-3-Clause
// VTK adapter: the volume is copied into a vtkImageData in index space (after block averaging),
// flying edges contours it, and the vertices are mapped to LPS through the volume's own geometry
// (so an oblique or left-handed grid comes out right without VTK's direction support).
#include "ignav/imaging/isosurface.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

namespace ignav::imaging {
namespace {

struct Blocks {
  int in_plane = 1, through = 1;
};

Blocks choose_blocks(const std::array<std::size_t, 3>& d, std::size_t max_voxels) {
  Blocks b;
  const auto count = [&](int f, int g) {
    const auto up = [](std::size_t n, int k) { return (n + static_cast<std::size_t>(k) - 1) / static_cast<std::size_t>(k); };
    return up(d[0], f) * up(d[1], f) * up(d[2], g);
  };
  if (max_voxels == 0) return b;
  // In plane first (CT slices are usually finer than their spacing), then through the slices too.
  while (count(b.in_plane, b.through) > max_voxels && b.in_plane < 64) {
    ++b.in_plane;
    if (count(b.in_plane, b.through) > max_voxels && b.in_plane > 2 * b.through) ++b.through;
  }
  return b;
}

}  // namespace

Result<Isosurface> isosurface(const Volume& v, const IsosurfaceOptions& options) {
  const auto& d = v.dimensions;
  if (d[0] < 2 || d[1] < 2 || d[2] < 2)
    return fail(Errc::invalid_argument, fmt::format("the volume is {} x {} x {} voxels; an isosurface needs at least 2 along each axis", d[0], d[1], d[2]));
  if (v.voxels.size() != v.voxel_count())
    return fail(Errc::invalid_argument, fmt::format("the volume holds {} voxels, its dimensions say {}", v.voxels.size(), v.voxel_count()));
  if (!std::isfinite(options.threshold)) return fail(Errc::invalid_argument, fmt::format("threshold {} must be finite", options.threshold));

  const Blocks b = choose_blocks(d, options.max_voxels);
  const int n[3] = {static_cast<int>((d[0] + b.in_plane - 1) / b.in_plane), static_cast<int>((d[1] + b.in_plane - 1) / b.in_plane),
                    static_cast<int>((d[2] + b.through - 1) / b.through)};
  vtkNew<vtkImageData> image;
  image->SetDimensions(n[0], n[1], n[2]);
  image->SetSpacing(1, 1, 1);
  image->SetOrigin(0, 0, 0);
  vtkNew<vtkFloatArray> scalars;
  scalars->SetNumberOfTuples(static_cast<vtkIdType>(n[0]) * n[1] * n[2]);
  float* out = scalars->GetPointer(0);
  const int f[3] = {b.in_plane, b.in_plane, b.through};
  for (int K = 0; K < n[2]; ++K)
    for (int J = 0; J < n[1]; ++J)
      for (int I = 0; I < n[0]; ++I) {
        double sum = 0;
        int count = 0;
        for (std::size_t k = static_cast<std::size_t>(K * f[2]); k < std::min(d[2], static_cast<std::size_t>((K + 1) * f[2])); ++k)
          for (std::size_t j = static_cast<std::size_t>(J * f[1]); j < std::min(d[1], static_cast<std::size_t>((J + 1) * f[1])); ++j)
            for (std::size_t i = static_cast<std::size_t>(I * f[0]); i < std::min(d[0], static_cast<std::size_t>((I + 1) * f[0])); ++i) {
              sum += v.at(i, j, k);
              ++count;
            }
        out[I + n[0] * (J + static_cast<std::size_t>(n[1]) * K)] = static_cast<float>(sum / count);
      }
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, options.threshold);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkPolyData* poly = contour->GetOutput();
  if (!poly || poly->GetNumberOfPolys() == 0)
    return fail(Errc::not_found, fmt::format("nothing in the volume crosses {:g} (its values run from {:g} to {:g})", options.threshold,
                                             *std::min_element(v.voxels.begin(), v.voxels.end()), *std::max_element(v.voxels.begin(), v.voxels.end())));

  Isosurface result;
  result.block_in_plane = b.in_plane;
  result.block_through = b.through;
  const Affine3 T = v.T_lps_ijk();
  vtkPoints* points = poly->GetPoints();
  result.mesh.points.reserve(static_cast<std::size_t>(points->GetNumberOfPoints()));
  std::vector<Eigen::Vector3d> index_points;
  index_points.reserve(static_cast<std::size_t>(points->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
    double x[3];
    points->GetPoint(i, x);
    // A block's value sits at its centre: original index = f * block index + (f - 1) / 2.
    const Eigen::Vector3d ijk(f[0] * x[0] + 0.5 * (f[0] - 1), f[1] * x[1] + 0.5 * (f[1] - 1), f[2] * x[2] + 0.5 * (f[2] - 1));
    index_points.push_back(Eigen::Vector3d(x[0], x[1], x[2]));
    result.mesh.points.push_back(T * ijk);
  }
  vtkCellArray* polys = poly->GetPolys();
  result.mesh.triangles.reserve(static_cast<std::size_t>(polys->GetNumberOfCells()));
  vtkNew<vtkIdList> ids;
  for (polys->InitTraversal(); polys->GetNextCell(ids);) {
    if (ids->GetNumberOfIds() != 3) continue;
    result.mesh.triangles.push_back({static_cast<std::uint32_t>(ids->GetId(0)), static_cast<std::uint32_t>(ids->GetId(1)), static_cast<std::uint32_t>(ids->GetId(2))});
  }

  // Wind the triangles so their normals point to lower values (out of bone, out of plastic): vote
  // with the image gradient over a spread of triangles, in index space, then account for a grid
  // that is left-handed in patient space.
  const auto value = [&](int i, int j, int k) {
    i = std::clamp(i, 0, n[0] - 1);
    j = std::clamp(j, 0, n[1] - 1);
    k = std::clamp(k, 0, n[2] - 1);
    return static_cast<double>(out[i + n[0] * (j + static_cast<std::size_t>(n[1]) * k)]);
  };
  long vote = 0;
  const std::size_t stride = std::max<std::size_t>(1, result.mesh.triangles.size() / 500);
  for (std::size_t t = 0; t < result.mesh.triangles.size(); t += stride) {
    const auto& tri = result.mesh.triangles[t];
    const Eigen::Vector3d a = index_points[tri[0]], bb = index_points[tri[1]], c = index_points[tri[2]];
    const Eigen::Vector3d normal = (bb - a).cross(c - a);
    const Eigen::Vector3d m = (a + bb + c) / 3;
    const int i = static_cast<int>(std::lround(m.x())), j = static_cast<int>(std::lround(m.y())), k = static_cast<int>(std::lround(m.z()));
    const Eigen::Vector3d gradient(value(i + 1, j, k) - value(i - 1, j, k), value(i, j + 1, k) - value(i, j - 1, k), value(i, j, k + 1) - value(i, j, k - 1));
    const double s = normal.dot(gradient);
    vote += s > 0 ? 1 : s < 0 ? -1 : 0;
  }
  const bool left_handed = T.linear().determinant() < 0;
  if ((vote > 0) != left_handed)
    for (auto& tri : result.mesh.triangles) std::swap(tri[1], tri[2]);
  result.area_mm2 = surface_area_mm2(result.mesh);
  return result;
}

}  // namespace ignav::imaging
