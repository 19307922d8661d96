// SPDX-License-Identifier: BSD-3-Clause
// Transforms: 4x4 text matrices (one or many per file, or a folder of files), ITK transform files
// (.tfm, .txt) and JSON.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::io {

/// A 4x4 from a file, with its wire name when the format carries one ("StylusTipToStylus"), else "".
struct NamedMatrix {
  std::string name;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();  ///< T_to_from for the frames in name; mm
};

/// Row-major 4x4 matrices as a stream of numbers (16 per matrix; whitespace or commas; rows on one
/// line or split over four; '#' comments). The count must be a multiple of 16 and every last row
/// (0 0 0 1).
[[nodiscard]] Result<std::vector<Eigen::Matrix4d>> parse_matrices(std::string_view text);

/// Matrices from a path:
///  - a folder: every regular file in natural name order ("pose2" before "pose10"), each parsed as text;
///  - ".tfm", or ".txt" starting "#Insight Transform File": ITK, see read_itk_transform;
///  - ".json": see read_transforms_json;
///  - anything else: text as parse_matrices.
[[nodiscard]] Result<std::vector<Eigen::Matrix4d>> read_matrices(const std::filesystem::path& path);
[[nodiscard]] Result<void> write_matrices(const std::filesystem::path& path, const std::vector<Eigen::Matrix4d>& T);

/// ITK transform files store the resampling direction: the transform maps points of the fixed
/// (output) space into the moving space, i.e. Slicer's "FromParent". A navigation transform
/// T_to_from maps the moving frame into the fixed one, so import inverts the file's transform and
/// export inverts again. Handles AffineTransform, MatrixOffsetTransformBase, Rigid3DTransform,
/// Euler3DTransform, VersorRigid3DTransform, Similarity3DTransform, TranslationTransform (double or
/// float) and CompositeTransforms of them, with FixedParameters as the centre of rotation. LPS, as ITK.
[[nodiscard]] Result<Eigen::Matrix4d> parse_itk_transform(std::string_view text);
[[nodiscard]] Result<Eigen::Matrix4d> read_itk_transform(const std::filesystem::path& path);
[[nodiscard]] Result<void> write_itk_transform(const std::filesystem::path& path, const Eigen::Matrix4d& T_to_from);

/// JSON: {"name": "StylusTipToStylus", "matrix": [16 numbers row-major, or 4 rows of 4]} or
/// {"transforms": [such objects]}; "T" is accepted for "matrix". Unknown keys are errors.
[[nodiscard]] Result<std::vector<NamedMatrix>> parse_transforms_json(std::string_view text);
[[nodiscard]] Result<std::vector<NamedMatrix>> read_transforms_json(const std::filesystem::path& path);
[[nodiscard]] Result<void> write_transforms_json(const std::filesystem::path& path, const std::vector<NamedMatrix>& T);

}  // namespace ignav::io
