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
/// A JSON document from a file: not_found for a missing file, io naming the path and the parser's
/// message (with the byte where it stopped) for one that is not JSON. Files larger than 64 MiB are
/// refused (invalid_argument).
[[nodiscard]] Result<nlohmann::json> read_json_file(const std::filesystem::path& path);

}  // namespace ignav::io
