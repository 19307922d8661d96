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

/// "--board chessboard:COLSxROWS" (inner corners, at least 2x2),
/// "--board charuco:SQUARESXxSQUARESY:MARKER_MM[:DICTIONARY]" (squares across and down, the marker's
/// edge, DICT_4X4_50 by default), "--board circles:COLSxROWS" (a symmetric grid of circles, at
/// least 3x3) or "--board acircles:COLSxROWS" (OpenCV's asymmetric grid: COLS circles a row, ROWS
/// rows, each row shifted half a pitch; at least 2x3), the spelling every command uses. The square's
/// edge, or the circles' spacing, is --square-mm (--spacing-mm): centre to centre along a
/// symmetric grid's rows and columns; for an asymmetric grid, the distance between neighbouring
/// rows, which is half the pitch along a row (OpenCV's convention).
struct BoardSpec {
  bool charuco = false;
  bool circles = false;     ///< a grid of circles
  bool asymmetric = false;  ///< its rows shifted half a pitch (acircles)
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
