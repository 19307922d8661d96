// SPDX-License-Identifier: BSD-3-Clause
// Tool definitions (JSON): a rigid body of printed ArUco markers, each with its id, edge length and
// pose in the tool frame, plus an optional tip from pivot calibration.
//
// {
//   "tools": [{
//     "name": "Stylus",
//     "dictionary": "DICT_4X4_50",
//     "markers": [{"id": 3, "size_mm": 40.0, "T_tool_marker": [16 numbers, row-major]}],
//     "tip_mm": [0.0, 0.0, 150.0],
//     "hotspots": [{"name": "Next view", "action": "view.next", "p_tool_mm": [60, 0, 0], "radius_mm": 10}]
//   }]
// }
// A file may also hold one tool object at the top level. The marker frame has its origin at the
// marker centre, x to the right and y up in the printed image, z out of the paper (OpenCV's
// convention for estimatePoseSingleMarkers).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::io {

struct MarkerDefinition {
  int id = 0;
  double size_mm = 0.0;  ///< edge length of the black square
  Rigid3 T_tool_marker = Rigid3::Identity();
};

/// A place on a tracked panel (a virtual keyboard) that triggers an action when the pointer's tip
/// rests on it.
struct HotspotDefinition {
  std::string name;    ///< what the user reads on the panel, e.g. "Next fiducial"
  std::string action;  ///< what it does, e.g. "registration.skip" (the app knows the actions)
  Eigen::Vector3d p_tool_mm = Eigen::Vector3d::Zero();
  double radius_mm = 10.0;
};

struct ToolDefinition {
  std::string name;        ///< frame name, e.g. "Stylus" (wire names: "StylusToReference")
  std::string dictionary;  ///< an OpenCV predefined dictionary name, e.g. "DICT_4X4_50"
  std::vector<MarkerDefinition> markers;
  std::optional<Eigen::Vector3d> p_tool_tip_mm;  ///< from pivot calibration
  std::vector<HotspotDefinition> hotspots = {};   ///< a virtual keyboard's keys, in the tool frame
};

/// Errors (invalid_argument) name the tool, the marker and the field: unknown keys, an unknown
/// dictionary, an id outside the dictionary, duplicate ids or names, a size <= 0, a non-rigid pose.
[[nodiscard]] Result<std::vector<ToolDefinition>> parse_tool_definitions(std::string_view json_text);
[[nodiscard]] Result<std::vector<ToolDefinition>> read_tool_definitions(const std::filesystem::path& path);
[[nodiscard]] Result<void> write_tool_definitions(const std::filesystem::path& path,
                                                  const std::vector<ToolDefinition>& tools);

/// Number of marker ids in an OpenCV predefined dictionary ("DICT_4X4_50" -> 50); nullopt if unknown.
[[nodiscard]] std::optional<int> dictionary_size(std::string_view name);

}  // namespace ignav::io
