// SPDX-License-Identifier: BSD-3-Clause
// The spellings the command line's values share, parsed where the tasks take them: three numbers,
// an image size, a calibration board, a network address.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::tasks {

/// "1,2.5,-3,4" -> `count` finite numbers; the error names the option, the text and the spelling
/// expected (e.g. "x1,y1,x2,y2").
[[nodiscard]] Result<std::vector<double>> parse_numbers(std::string_view text, std::size_t count, std::string_view what, std::string_view spelled);

/// "1.5,2,3" -> three numbers; error names the value.
[[nodiscard]] Result<std::array<double, 3>> parse_triplet(std::string_view text, std::string_view what);

/// "--size WIDTHxHEIGHT" in pixels (16..8192 each); the error names the text.
[[nodiscard]] Result<std::pair<int, int>> parse_size(const std::string& text);

/// "--board chessboard:COLSxROWS" (inner corners, at least 2x2) or
/// "--board charuco:SQUARESXxSQUARESY:MARKER_MM[:DICTIONARY]" (squares across and down, the marker's
/// edge, DICT_4X4_50 by default), the spelling every command uses; the square's edge is --square-mm.
struct BoardSpec {
  bool charuco = false;
  bool check = false;  ///< "check": the calibration check pattern (sim camera only)
  int cols = 0;  ///< chessboard: inner corners; ChArUco: squares
  int rows = 0;
  double marker_mm = 0.0;
  std::string dictionary = "DICT_4X4_50";
};
[[nodiscard]] Result<BoardSpec> parse_board(const std::string& text);

/// "HOST:PORT" (a name or an address, a port 1-65535); the error names the option and the text.
struct Endpoint {
  std::string host;
  std::uint16_t port = 0;
};
[[nodiscard]] Result<Endpoint> parse_endpoint(std::string_view text, std::string_view what);

}  // namespace ignav::tasks
