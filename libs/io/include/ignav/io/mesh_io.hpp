// SPDX-License-Identifier: BSD-3-Clause
// Meshes and point clouds: STL (ASCII, binary), PLY (ASCII, binary little/big endian), VTK legacy
// POLYDATA (ASCII, binary; file versions up to 5.1) and Wavefront OBJ. Coordinates are kept as the
// file has them (mm, in the file's frame); no LPS/RAS conversion is applied to meshes.
#pragma once

#include <filesystem>

#include "ignav/core/mesh.hpp"
#include "ignav/core/result.hpp"

namespace ignav::io {

/// Reads by extension (.stl, .ply, .vtk, .obj). Polygons are fan-triangulated, triangle strips split,
/// STL's unshared vertices merged. io errors for truncated data or a wrong magic; invalid_argument
/// for NaN/Inf coordinates, out-of-range indices or inconsistent counts (the values named).
[[nodiscard]] Result<Mesh> read_mesh(const std::filesystem::path& path);

/// A surface model for registration: a mesh file as read_mesh reads it, or a point set file
/// (x y z text with an optional count line, .mrk.json, .fcsv; see point_set_io.hpp) as a point
/// cloud, a Mesh with points only. A PLY or VTK without faces is a point cloud too.
[[nodiscard]] Result<Mesh> read_mesh_or_points(const std::filesystem::path& path);

struct MeshWriteOptions {
  bool binary = true;  ///< STL, PLY and VTK; OBJ is always text
};

/// Writes by extension. STL keeps triangles only; PLY and VTK keep normals and point scalars.
[[nodiscard]] Result<void> write_mesh(const std::filesystem::path& path, const Mesh& mesh,
                                      const MeshWriteOptions& options = {});

[[nodiscard]] bool is_mesh_file(const std::filesystem::path& path);

}  // namespace ignav::io
