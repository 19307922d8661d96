// SPDX-License-Identifier: BSD-3-Clause
// Volumes: DICOM series (a folder), NRRD/NHDR, MHA/MHD, NIfTI (.nii, .nii.gz). Geometry is kept
// exactly: origin, spacing and direction in LPS, so Volume::T_lps_ijk() is the file's mapping.
#pragma once

#include <filesystem>

#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::io {

/// Reads a volume. A folder is read as one DICOM series: slices are sorted by ImagePositionPatient
/// along the slice normal (never by file name). Errors:
///  - invalid_argument: mixed series (several SeriesInstanceUIDs, orientations or slice sizes, each
///    named), uneven slice spacing (the gap and the slices on each side named), duplicate slices,
///    NaN/Inf voxels, more than one component per voxel;
///  - io: truncated or corrupt file, wrong magic; not_found: no such path or no DICOM in the folder.
[[nodiscard]] Result<Volume> read_volume(const std::filesystem::path& path);

struct VolumeWriteOptions {
  bool compress = true;  ///< gzip for NRRD/MHA (.mha becomes zlib-compressed); .nii.gz is always compressed
  bool two_dimensional = false;  ///< write a one-slice volume as a 2D image (a radiograph)
};

/// Writes NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd) or NIfTI (.nii, .nii.gz), voxels converted to
/// volume.stored_type. invalid_argument for an unknown extension or inconsistent sizes.
[[nodiscard]] Result<void> write_volume(const std::filesystem::path& path, const Volume& volume,
                                        const VolumeWriteOptions& options = {});

/// True for the extensions read_volume reads as a single file.
[[nodiscard]] bool is_volume_file(const std::filesystem::path& path);

}  // namespace ignav::io

namespace ignav::io {

/// The volume as an uncompressed single-file NIfTI-1 (.nii) in memory, for the browser viewer:
/// the sform (and qform) hold the RAS mapping that NIfTI defines, so a NIfTI reader places every
/// voxel where read_volume places it in LPS. Voxels are stored as volume.stored_type, rounded and
/// clamped to its range (float64 is stored as float32). invalid_argument for an empty volume or
/// sizes that do not match.
[[nodiscard]] Result<std::string> encode_nifti1(const Volume& volume);

}  // namespace ignav::io
