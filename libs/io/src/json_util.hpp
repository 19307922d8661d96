// SPDX-License-Identifier: BSD-3-Clause
// The one place that turns text into a JSON document for io's readers (not installed).
#pragma once

#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"

namespace ignav::io::detail {

/// The document, or an io error for text that is not JSON (a truncated file, usually).
[[nodiscard]] inline Result<nlohmann::json> parse_json(std::string_view text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return fail(Errc::io, fmt::format("not valid JSON (truncated?): {}", e.what()));
  }
}

}  // namespace ignav::io::detail
