// SPDX-License-Identifier: BSD-3-Clause
// Point sets: Slicer markups (.mrk.json, schema 1.0, LPS or RAS), legacy Slicer .fcsv, and plain
// x y z text. In memory every point is LPS (patient) millimetres; RAS files are converted.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav::io {

struct ControlPoint {
  std::string label;
  Eigen::Vector3d p_lps_mm = Eigen::Vector3d::Zero();
  bool defined = true;  ///< Slicer's positionStatus "defined" (undefined points have no position)
  std::string description;
};

/// One markups node: "Fiducial" (points), "Line" (entry -> target), "Curve", "Angle", "Plane", "ROI".
struct Markup {
  std::string type = "Fiducial";
  std::string name;
  std::vector<ControlPoint> points;
};

enum class PatientFrame { lps, ras };

struct MarkupsWriteOptions {
  PatientFrame coordinate_system = PatientFrame::lps;  ///< what the file says and holds (.mrk.json)
};

/// .mrk.json, .fcsv, or x y z text (.txt, .xyz, .csv, .pts): text gives one Fiducial markup whose
/// points are labelled P-1, P-2, ... Errors name the line or JSON field and the value found.
[[nodiscard]] Result<std::vector<Markup>> read_markups(const std::filesystem::path& path);
/// .mrk.json (coordinate system per options), .fcsv (always RAS, as Slicer's legacy format), or text.
[[nodiscard]] Result<void> write_markups(const std::filesystem::path& path, const std::vector<Markup>& markups,
                                         const MarkupsWriteOptions& options = {});

/// The defined points of all markups in the file, in order (LPS mm).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> read_points(const std::filesystem::path& path);

/// Plain text: one "x y z" row per point (commas or whitespace), '#' comments, and an optional first
/// line holding only the point count (which must then match). Coordinates are taken as they are.
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> parse_xyz(std::string_view text);
[[nodiscard]] Result<void> write_xyz(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points);

[[nodiscard]] bool is_point_set_file(const std::filesystem::path& path);

}  // namespace ignav::io
