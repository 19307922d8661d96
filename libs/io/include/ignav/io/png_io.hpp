// SPDX-License-Identifier: BSD-3-Clause
// A fast PNG decoder for camera frames stored as files: 8-bit, non-interlaced PNGs (grey, grey
// with alpha, RGB, RGBA, palette) decoded in one inflate over the joined IDAT chunks (libdeflate)
// and one pass of the row filters. Every chunk's CRC and the zlib stream's Adler-32 are checked.
// Other variants (1-, 2-, 4- and 16-bit samples, Adam7 interlacing) are reported by the header so
// a caller can hand them to a general decoder.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::io {

struct PngHeader {
  int width = 0;        ///< px
  int height = 0;       ///< px
  int bit_depth = 0;    ///< bits per sample: 1, 2, 4, 8 or 16
  int color_type = 0;   ///< 0 grey, 2 RGB, 3 palette, 4 grey + alpha, 6 RGBA
  bool interlaced = false;
  /// Whether decode_png reads this file: 8-bit samples, no interlacing, at most 2^28 px.
  [[nodiscard]] bool decodable() const {
    return bit_depth == 8 && !interlaced && static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) <= (std::uint64_t{1} << 28);
  }
};

enum class PngPixels : int;
/// Channels that decode_png writes for this header: 1 for grey (or grey wanted), else 3.
[[nodiscard]] int output_channels(const PngHeader& header, PngPixels want);

/// The IHDR chunk of a PNG file. io when the bytes are not a PNG or the header is cut short;
/// invalid_argument when its values are not ones the PNG specification allows (zero or more than
/// 2^31 - 1 px, an unknown colour type or a bit depth that colour type cannot have).
[[nodiscard]] Result<PngHeader> read_png_header(std::span<const std::uint8_t> file);

enum class PngPixels : int {
  grey,       ///< one channel; colour converted with ITU-R BT.601 weights (as OpenCV's BGR2GRAY)
  as_stored,  ///< grey stays one channel, colour becomes BGR (OpenCV's order); alpha is dropped
};

struct DecodedImage {
  int width = 0;
  int height = 0;
  int channels = 0;                  ///< 1 or 3
  std::vector<std::uint8_t> pixels;  ///< row-major, width * channels bytes per row, no padding
};

/// Decodes a PNG into `out`, reusing its buffer. io for a truncated or corrupt file (a chunk's CRC,
/// the inflate stream, an unknown row filter, a palette index past the palette); invalid_argument
/// for a file the header says is not decodable().
[[nodiscard]] Result<void> decode_png(std::span<const std::uint8_t> file, PngPixels want, DecodedImage& out);
/// The same into a caller's buffer of exactly width * height * output_channels bytes (an image's
/// own memory, so no copy follows); invalid_argument when its size differs.
[[nodiscard]] Result<void> decode_png(std::span<const std::uint8_t> file, PngPixels want, std::span<std::uint8_t> pixels);

}  // namespace ignav::io
