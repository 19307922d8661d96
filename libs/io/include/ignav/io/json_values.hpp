// SPDX-License-Identifier: BSD-3-Clause
// How ignav writes geometry into JSON (command reports, the page's messages, sidecar files): a
// point as [x, y, z], a 4x4 transform as 16 numbers in row-major order.
#pragma once

#include <filesystem>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"

namespace ignav::io {

/// [x, y, z]
[[nodiscard]] nlohmann::json json_xyz(const Eigen::Vector3d& p);
/// The 16 entries, row by row.
[[nodiscard]] nlohmann::json to_json_row_major(const Eigen::Matrix4d& T);
/// Writes a JSON document (indented) to a file; io error naming the path.
[[nodiscard]] Result<void> write_json_file(const std::filesystem::path& path, const nlohmann::json& doc);

}  // namespace ignav::io
