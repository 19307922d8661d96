// SPDX-License-Identifier: BSD-3-Clause
// What a file holds, told from its name and, where that is ambiguous, from a look inside: the one
// place the command line, the viewer and the tests sniff files.
#pragma once

#include <filesystem>
#include <optional>
#include <string_view>

#include "ignav/core/result.hpp"

namespace ignav::io {

/// What a path holds, from its extension and, where that is ambiguous (.mha, .nrrd, .json, .txt, a
/// folder), from a look at its content.
enum class FileKind { volume, mesh, points, transforms, recording, camera, tools };
[[nodiscard]] std::string_view to_string(FileKind kind);
/// not_found for a missing path; invalid_argument for a name whose kind cannot be told.
[[nodiscard]] Result<FileKind> detect_kind(const std::filesystem::path& path);
/// The kind a path to be written asks for by its name; .mha and .nrrd follow the input (a volume
/// or a recording), .json and .txt follow it where it has a JSON or text form. nullopt when the
/// name says nothing.
[[nodiscard]] std::optional<FileKind> output_kind(const std::filesystem::path& out, FileKind in);

}  // namespace ignav::io
