// SPDX-License-Identifier: BSD-3-Clause
// Plain-data boundary to ITK. ITK 5.2 bundles its own Eigen, so the translation unit behind this
// header (itk_adapter.cpp) must never see system Eigen, and this header must not include it.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "ignav/core/result.hpp"
#include "ignav/core/scalar_type.hpp"

namespace ignav::io::itk_adapter {

struct PlainVolume {
  std::array<std::size_t, 3> dimensions{};
  std::array<double, 3> spacing{1, 1, 1};
  std::array<double, 3> origin{};
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major; columns are the axes
  std::vector<float> voxels;
  ScalarType stored_type = ScalarType::float32;
  /// 2 for an image written as 2D (dimensions[2] must be 1) or read from a 2D file; else 3.
  unsigned file_dimensions = 3;
};

enum class FileFormat { nrrd, metaimage, nifti };

/// Reads one image file with the ITK IO of the given format (no factory guessing).
[[nodiscard]] Result<PlainVolume> read_image(const std::string& path, FileFormat format);

/// Writes one image, converting voxels to stored_type (rounded and clamped for integer types).
[[nodiscard]] Result<void> write_image(const std::string& path, FileFormat format, const PlainVolume& volume,
                                       bool compress);

struct DicomHeader {
  std::string file;
  std::string series_uid;
  std::array<double, 3> position{};   // ImagePositionPatient, LPS mm
  std::array<double, 6> orientation{};  // ImageOrientationPatient: row then column direction
  std::array<unsigned, 2> size{};     // columns, rows
  std::array<double, 2> pixel_spacing{};
};

/// True when GDCM recognises the file as DICOM (cheap check of the preamble).
[[nodiscard]] bool is_dicom(const std::string& path);
[[nodiscard]] Result<DicomHeader> read_dicom_header(const std::string& path);

/// Reads a series whose files are already sorted along the slice normal.
[[nodiscard]] Result<PlainVolume> read_dicom_series(const std::vector<std::string>& sorted_files);

}  // namespace ignav::io::itk_adapter
