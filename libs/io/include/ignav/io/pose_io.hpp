// SPDX-License-Identifier: BSD-3-Clause
// Poses as commands read them: many from 4x4 text or a PLUS recording (through the frame graph),
// one rigid transform from a matrix file, a tool's tip from a matrix or a pivot calibration's JSON.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::io {

/// Poses from 4x4 text (a file or a folder of them) or from a PLUS recording, where the named
/// transform may be stored directly or follow through the frame graph from those that are
/// (StylusToReference from StylusToTracker and ReferenceToTracker). With one transform recorded,
/// `transform` may be empty. Errors about the transform call it by `option`, the way the caller
/// asked for it (the command line's "--transform").
struct LoadedPoses {
  std::vector<Rigid3> poses;
  std::size_t skipped = 0;           ///< recording frames without a valid transform
  std::string transform;             ///< the name used (recordings)
  std::vector<double> timestamps_s;  ///< recordings: per pose; matrices: the pose's index
};
[[nodiscard]] Result<LoadedPoses> load_poses(const std::filesystem::path& path, const std::string& transform,
                                             std::string_view option);

/// One rigid 4x4 from a matrix file (see read_matrices); the error names `what` (the option or
/// role that asked for it) and the path.
[[nodiscard]] Result<Rigid3> read_rigid_file(const std::filesystem::path& path, std::string_view what);

/// The tip in the tool frame: a 4x4 StylusTipToStylus matrix file, or the JSON that ignav
/// calibrate pivot writes (p_tool_tip_mm).
[[nodiscard]] Result<Eigen::Vector3d> read_tip(const std::filesystem::path& path);

}  // namespace ignav::io
