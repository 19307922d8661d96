// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/options.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include <fmt/format.h>

namespace ignav::tasks {

Result<std::array<double, 3>> parse_triplet(std::string_view text, std::string_view what) {
  std::array<double, 3> out{};
  std::size_t start = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto comma = text.find(',', start);
    if ((i < 2) == (comma == std::string_view::npos)) {
      return fail(Errc::invalid_argument, fmt::format("{} '{}' must be three numbers X,Y,Z", what, text));
    }
    const std::string part(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    try {
      std::size_t used = 0;
      out[i] = std::stod(part, &used);
      if (used != part.size() || !std::isfinite(out[i])) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      return fail(Errc::invalid_argument, fmt::format("{} '{}': '{}' is not a number", what, text, part));
    }
    start = comma + 1;
  }
  return out;
}

Result<std::pair<int, int>> parse_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 16 || h < 16 || w > 8192 || h > 8192) {
    return fail(Errc::invalid_argument, fmt::format("--size '{}' must be WIDTHxHEIGHT in pixels, e.g. 640x480", text));
  }
  return std::pair{w, h};
}

Result<BoardSpec> parse_board(const std::string& text) {
  BoardSpec b;
  char end = '\0';
  if (std::sscanf(text.c_str(), "chessboard:%dx%d%c", &b.cols, &b.rows, &end) == 2) {
    if (b.cols < 2 || b.rows < 2) return fail(Errc::invalid_argument, fmt::format("--board {}: at least 2x2 inner corners", text));
    return b;
  }
  if (text == "check") {
    b.check = true;
    return b;
  }
  if (text.starts_with("charuco:")) {
    b.charuco = true;
    int consumed = 0;
    if (std::sscanf(text.c_str(), "charuco:%dx%d:%lf%n", &b.cols, &b.rows, &b.marker_mm, &consumed) != 3 || b.cols < 2 ||
        b.rows < 2 || !(b.marker_mm > 0) || !std::isfinite(b.marker_mm)) {
      return fail(Errc::invalid_argument, fmt::format("--board '{}' must be charuco:SQUARESXxSQUARESY:MARKER_MM[:DICTIONARY] "
                                                      "(at least 2x2 squares, e.g. charuco:7x5:15:DICT_4X4_50)",
                                                      text));
    }
    const std::string rest = text.substr(static_cast<std::size_t>(consumed));
    if (rest.size() > 1 && rest[0] == ':') {
      b.dictionary = rest.substr(1);
    } else if (!rest.empty()) {
      return fail(Errc::invalid_argument, fmt::format("--board '{}': unexpected '{}' after the marker size", text, rest));
    }
    return b;
  }
  return fail(Errc::invalid_argument, fmt::format("--board '{}' must be chessboard:COLSxROWS (inner corners, e.g. chessboard:9x6) "
                                                  "or charuco:SQUARESXxSQUARESY:MARKER_MM[:DICTIONARY]",
                                                  text));
}

}  // namespace ignav::tasks
