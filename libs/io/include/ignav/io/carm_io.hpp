// SPDX-License-Identifier: BSD-3-Clause
// The C-arm's files: the geometry (JSON, one entry per view, millimetres in the C-arm frame) and
// the radiographs (2D float32 NRRD or MHA: per pixel the line integral of attenuation, or raw
// detector intensity to be converted with a flat field).
//   {"views": [{"name": "AP", "image": "ap.nrrd", "source_mm": [x, y, z],
//               "detector_origin_mm": [x, y, z], "detector_u": [x, y, z], "detector_v": [x, y, z],
//               "pixel_mm": [su, sv], "size_px": [columns, rows]}]}
// `image` is relative to the geometry file's folder; `detector_origin_mm` is the centre of pixel
// (0, 0); `detector_u` and `detector_v` are unit vectors along increasing column and row.
#pragma once

#include <filesystem>
#include <vector>

#include "ignav/core/carm.hpp"
#include "ignav/core/result.hpp"

namespace ignav::io {

/// Every view checked (check_view); names unique. Errors name the file, the view and the key.
[[nodiscard]] Result<std::vector<CarmView>> read_carm_geometry(const std::filesystem::path& path);
[[nodiscard]] Result<void> write_carm_geometry(const std::filesystem::path& path, const std::vector<CarmView>& views);
/// The view's image beside the geometry file.
[[nodiscard]] std::filesystem::path view_image_path(const std::filesystem::path& geometry, const CarmView& view);

/// A 2D image (or a volume of one slice); invalid_argument for more slices or non-finite values.
[[nodiscard]] Result<Radiograph> read_radiograph(const std::filesystem::path& path);
/// Written as a 2D float32 image, its pixel spacing the view's.
[[nodiscard]] Result<void> write_radiograph(const std::filesystem::path& path, const Radiograph& image, const Eigen::Vector2d& pixel_mm);
/// Raw intensity to line integrals: -log(I / I0), I clamped to at least I0 * 1e-6 (no infinities).
[[nodiscard]] Result<Radiograph> flat_field(const Radiograph& intensity, double I0);

}  // namespace ignav::io
