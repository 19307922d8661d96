// SPDX-License-Identifier: BSD-3-Clause
// `ignav info PATH`: what a file holds, as a report (JSON), its kind sniffed from its name and
// content (io/file_kind.hpp): a volume (grid, spacing, orientation, value range), a mesh, a point
// set, transforms, a tracking recording, a camera calibration, tool definitions.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"

namespace ignav::tasks {

/// The report has "kind" and the kind's facts; the readers' errors, naming the file.
[[nodiscard]] Result<nlohmann::json> describe_file(const std::filesystem::path& path);

}  // namespace ignav::tasks
