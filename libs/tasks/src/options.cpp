// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace ignav::tasks {

Result<std::vector<double>> parse_numbers(std::string_view text, std::size_t count, std::string_view what, std::string_view spelled) {
  std::vector<double> out(count);
  std::size_t start = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const auto comma = text.find(',', start);
    if ((i + 1 < count) == (comma == std::string_view::npos))
      return fail(Errc::invalid_argument, fmt::format("{} '{}' must be {} numbers {}", what, text, count, spelled));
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

Result<std::array<double, 3>> parse_triplet(std::string_view text, std::string_view what) {
  auto v = parse_numbers(text, 3, what, "X,Y,Z");
  if (!v) return std::unexpected(v.error());
  return std::array<double, 3>{(*v)[0], (*v)[1], (*v)[2]};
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
  for (const bool asymmetric : {false, true}) {
    const char* format = asymmetric ? "acircles:%dx%d%c" : "circles:%dx%d%c";
    if (std::sscanf(text.c_str(), format, &b.cols, &b.rows, &end) != 2) continue;
    const int min_cols = asymmetric ? 2 : 3, min_rows = 3;
    if (b.cols < min_cols || b.rows < min_rows || b.cols > 100 || b.rows > 100)
      return fail(Errc::invalid_argument, fmt::format("--board {}: a grid of circles needs at least {}x{} and at most 100x100", text, min_cols, min_rows));
    b.circles = true;
    b.asymmetric = asymmetric;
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
  return fail(Errc::invalid_argument, fmt::format("--board '{}' must be chessboard:COLSxROWS (inner corners, e.g. chessboard:9x6), "
                                                  "charuco:SQUARESXxSQUARESY:MARKER_MM[:DICTIONARY], circles:COLSxROWS (e.g. circles:7x7) "
                                                  "or acircles:COLSxROWS (e.g. acircles:4x11)",
                                                  text));
}

Result<Endpoint> parse_endpoint(std::string_view text, std::string_view what) {
  const auto colon = text.rfind(':');
  const auto bad = [&] { return fail(Errc::invalid_argument, fmt::format("{} '{}': give HOST:PORT, e.g. 127.0.0.1:18945", what, text)); };
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == text.size()) return bad();
  unsigned port = 0;
  const auto digits = text.substr(colon + 1);
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (ec != std::errc{} || end != digits.data() + digits.size() || port == 0 || port > 65535) return bad();
  return Endpoint{std::string(text.substr(0, colon)), static_cast<std::uint16_t>(port)};
}

}  // namespace ignav::tasks
