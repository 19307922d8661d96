// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/png_io.hpp"

#include <array>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string_view>

#include <fmt/format.h>
#include <libdeflate.h>

namespace ignav::io {
namespace {

constexpr std::array<std::uint8_t, 8> kSignature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint32_t kMaxChunk = 0x7fffffffU;

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

/// Samples per pixel as stored.
int stored_channels(int color_type) {
  switch (color_type) {
    case 0: return 1;
    case 2: return 3;
    case 3: return 1;
    case 4: return 2;
    case 6: return 4;
    default: return 0;
  }
}

bool depth_allowed(int color_type, int depth) {
  switch (color_type) {
    case 0: return depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16;
    case 3: return depth == 1 || depth == 2 || depth == 4 || depth == 8;
    case 2:
    case 4:
    case 6: return depth == 8 || depth == 16;
    default: return false;
  }
}

struct Chunk {
  std::string_view type;
  std::span<const std::uint8_t> data;
};

/// Walks the chunks after the signature, checking each one's length and CRC.
class ChunkReader {
 public:
  explicit ChunkReader(std::span<const std::uint8_t> file) : file_(file), pos_(kSignature.size()) {}
  [[nodiscard]] bool at_end() const { return pos_ == file_.size(); }

  Result<Chunk> next() {
    if (file_.size() - pos_ < 12) {
      return fail(Errc::io, fmt::format("PNG truncated: {} bytes left at offset {} where a chunk needs at least 12", file_.size() - pos_, pos_));
    }
    const std::uint8_t* p = file_.data() + pos_;
    const std::uint32_t length = be32(p);
    if (length > kMaxChunk || length > file_.size() - pos_ - 12) {
      return fail(Errc::io, fmt::format("PNG truncated: a chunk at offset {} says {} bytes, {} remain", pos_, length, file_.size() - pos_ - 12));
    }
    const std::string_view type(reinterpret_cast<const char*>(p + 4), 4);
    for (char c : type) {
      if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) {
        return fail(Errc::io, fmt::format("PNG corrupt: chunk type at offset {} is not four letters", pos_));
      }
    }
    const std::uint32_t stored_crc = be32(p + 8 + length);
    const auto crc = static_cast<std::uint32_t>(libdeflate_crc32(0, p + 4, length + 4));
    if (crc != stored_crc) {
      return fail(Errc::io, fmt::format("PNG corrupt: chunk '{}' at offset {} has CRC {:08x}, its bytes give {:08x}", type, pos_, stored_crc, crc));
    }
    pos_ += 12 + std::size_t{length};
    return Chunk{type, std::span<const std::uint8_t>(p + 8, length)};
  }

 private:
  std::span<const std::uint8_t> file_;
  std::size_t pos_;
};

Result<PngHeader> parse_header(std::span<const std::uint8_t> file, ChunkReader& reader) {
  if (file.size() < kSignature.size() || std::memcmp(file.data(), kSignature.data(), kSignature.size()) != 0) {
    return fail(Errc::io, "not a PNG file: the 8-byte signature is missing");
  }
  auto chunk = reader.next();
  if (!chunk) return std::unexpected(chunk.error());
  if (chunk->type != "IHDR" || chunk->data.size() != 13) {
    return fail(Errc::io, fmt::format("PNG corrupt: the first chunk is '{}' of {} bytes, expected IHDR of 13", chunk->type, chunk->data.size()));
  }
  const std::uint8_t* d = chunk->data.data();
  const std::uint32_t w = be32(d), h = be32(d + 4);
  if (w == 0 || h == 0 || w > kMaxChunk || h > kMaxChunk) {
    return fail(Errc::invalid_argument, fmt::format("PNG size {}x{} px: each side must be 1 to 2^31-1", w, h));
  }
  PngHeader header{static_cast<int>(w), static_cast<int>(h), d[8], d[9], d[12] == 1};
  if (!depth_allowed(header.color_type, header.bit_depth)) {
    return fail(Errc::invalid_argument, fmt::format("PNG colour type {} with bit depth {}: not a combination PNG allows", header.color_type, header.bit_depth));
  }
  if (d[10] != 0 || d[11] != 0 || d[12] > 1) {
    return fail(Errc::invalid_argument, fmt::format("PNG compression {}, filter {}, interlace {}: expected 0, 0 and 0 or 1", d[10], d[11], d[12]));
  }
  return header;
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

int paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

/// Undoes one row's filter in place; `prev` is the row above, already unfiltered (nullptr on the
/// first). The pixel to the left is carried in registers (a[]) rather than re-read from the row:
/// re-reading the byte just stored makes each byte wait for the previous store.
template <std::size_t Bpp>
void unfilter_row(int filter, std::uint8_t* row, const std::uint8_t* prev, std::size_t n) {
  std::array<std::uint8_t, Bpp> a{};  // the unfiltered pixel to the left (0 left of the row)
  std::array<std::uint8_t, Bpp> c{};  // the pixel above that one
  if (prev == nullptr) {
    if (filter == 2) return;                  // Up with nothing above: unchanged
    if (filter == 4) filter = 1;              // Paeth with nothing above is Sub
  }
  switch (filter) {
    case 1:
      for (std::size_t x = 0; x < n; x += Bpp) {
        for (std::size_t k = 0; k < Bpp; ++k) row[x + k] = a[k] = static_cast<std::uint8_t>(row[x + k] + a[k]);
      }
      return;
    case 2:
      for (std::size_t x = 0; x < n; ++x) row[x] = static_cast<std::uint8_t>(row[x] + prev[x]);
      return;
    case 3:
      for (std::size_t x = 0; x < n; x += Bpp) {
        for (std::size_t k = 0; k < Bpp; ++k) {
          const int up = prev != nullptr ? prev[x + k] : 0;
          row[x + k] = a[k] = static_cast<std::uint8_t>(row[x + k] + ((a[k] + up) >> 1));
        }
      }
      return;
    case 4:
      for (std::size_t x = 0; x < n; x += Bpp) {
        for (std::size_t k = 0; k < Bpp; ++k) {
          const std::uint8_t b = prev[x + k];
          row[x + k] = a[k] = static_cast<std::uint8_t>(row[x + k] + paeth(a[k], b, c[k]));
          c[k] = b;
        }
      }
      return;
    default: return;
  }
}

Result<void> unfilter(int filter, std::uint8_t* row, const std::uint8_t* prev, std::size_t n, std::size_t bpp, int y) {
  if (filter < 0 || filter > 4) return fail(Errc::io, fmt::format("PNG corrupt: row {} has filter type {}, expected 0 to 4", y, filter));
  if (filter == 0) return {};
  switch (bpp) {
    case 1: unfilter_row<1>(filter, row, prev, n); break;
    case 2: unfilter_row<2>(filter, row, prev, n); break;
    case 3: unfilter_row<3>(filter, row, prev, n); break;
    default: unfilter_row<4>(filter, row, prev, n); break;
  }
  return {};
}

std::uint8_t grey_of(int r, int g, int b) { return static_cast<std::uint8_t>((r * 9798 + g * 19235 + b * 3735 + 16384) >> 15); }

}  // namespace

Result<PngHeader> read_png_header(std::span<const std::uint8_t> file) {
  ChunkReader reader(file);
  return parse_header(file, reader);
}

int output_channels(const PngHeader& header, PngPixels want) {
  return (want == PngPixels::grey || header.color_type == 0 || header.color_type == 4) ? 1 : 3;
}

Result<void> decode_png(std::span<const std::uint8_t> file, PngPixels want, DecodedImage& out) {
  auto header = read_png_header(file);
  if (!header) return std::unexpected(header.error());
  if (header->decodable()) {
    out.pixels.resize(static_cast<std::size_t>(header->width) * static_cast<std::size_t>(header->height) *
                      static_cast<std::size_t>(output_channels(*header, want)));
  }
  if (auto ok = decode_png(file, want, std::span<std::uint8_t>(out.pixels)); !ok) return ok;
  out.width = header->width;
  out.height = header->height;
  out.channels = output_channels(*header, want);
  return {};
}

Result<void> decode_png(std::span<const std::uint8_t> file, PngPixels want, std::span<std::uint8_t> pixels) {
  ChunkReader reader(file);
  auto header = parse_header(file, reader);
  if (!header) return std::unexpected(header.error());
  const PngHeader& h = *header;
  if (!h.decodable()) {
    return fail(Errc::invalid_argument, fmt::format("PNG of {}x{} px with {}-bit samples{}: this decoder reads 8-bit, non-interlaced files "
                                                    "of up to 2^28 px",
                                                    h.width, h.height, h.bit_depth, h.interlaced ? ", interlaced" : ""));
  }
  const auto width = static_cast<std::size_t>(h.width), height = static_cast<std::size_t>(h.height);
  if (pixels.size() != width * height * static_cast<std::size_t>(output_channels(h, want))) {
    return fail(Errc::invalid_argument, fmt::format("PNG of {}x{} px with {} channels needs {} bytes, the buffer has {}", h.width, h.height,
                                                    output_channels(h, want), width * height * static_cast<std::size_t>(output_channels(h, want)),
                                                    pixels.size()));
  }

  // The chunks: the palette if any, and the IDAT stream joined.
  thread_local std::vector<std::uint8_t> stream;
  stream.clear();
  std::array<std::array<std::uint8_t, 3>, 256> palette{};
  std::size_t palette_size = 0;
  bool seen_end = false;
  while (!reader.at_end() && !seen_end) {
    auto chunk = reader.next();
    if (!chunk) return std::unexpected(chunk.error());
    if (chunk->type == "IDAT") {
      stream.insert(stream.end(), chunk->data.begin(), chunk->data.end());
    } else if (chunk->type == "PLTE") {
      if (chunk->data.empty() || chunk->data.size() % 3 != 0 || chunk->data.size() > 768) {
        return fail(Errc::io, fmt::format("PNG corrupt: PLTE of {} bytes, expected a multiple of 3 up to 768", chunk->data.size()));
      }
      palette_size = chunk->data.size() / 3;
      for (std::size_t i = 0; i < palette_size; ++i) std::memcpy(palette[i].data(), chunk->data.data() + 3 * i, 3);
    } else if (chunk->type == "IEND") {
      seen_end = true;
    } else if (chunk->type[0] >= 'A' && chunk->type[0] <= 'Z' && chunk->type != "IHDR") {
      return fail(Errc::invalid_argument, fmt::format("PNG has critical chunk '{}', which this decoder does not know", chunk->type));
    }
  }
  if (stream.empty()) return fail(Errc::io, "PNG has no image data (no IDAT chunk)");
  if (h.color_type == 3 && palette_size == 0) return fail(Errc::io, "PNG corrupt: a palette image without a PLTE chunk");

  // One inflate of the whole stream into the filtered rows.
  const auto bpp = static_cast<std::size_t>(stored_channels(h.color_type));
  const std::size_t row_bytes = width * bpp;
  thread_local std::vector<std::uint8_t> raw;
  raw.resize(height * (row_bytes + 1));
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> inflater(libdeflate_alloc_decompressor());
  if (!inflater) return fail(Errc::io, "PNG: the inflate state could not be allocated");
  std::size_t produced = 0;
  const libdeflate_result r = libdeflate_zlib_decompress(inflater.get(), stream.data(), stream.size(), raw.data(), raw.size(), &produced);
  if (r != LIBDEFLATE_SUCCESS || produced != raw.size()) {
    return fail(Errc::io, fmt::format("PNG corrupt: the image data inflates to {} bytes, {}x{} px of type {} needs {}",
                                      r == LIBDEFLATE_INSUFFICIENT_SPACE ? std::string("more than that") : fmt::format("{}", produced), h.width,
                                      h.height, h.color_type, raw.size()));
  }

  const auto channels = static_cast<std::size_t>(output_channels(h, want));

  std::array<std::uint8_t, 256> palette_grey{};
  for (std::size_t i = 0; i < palette_size; ++i) palette_grey[i] = grey_of(palette[i][0], palette[i][1], palette[i][2]);

  const std::uint8_t* prev = nullptr;
  for (std::size_t y = 0; y < height; ++y) {
    std::uint8_t* line = raw.data() + y * (row_bytes + 1);
    std::uint8_t* row = line + 1;
    if (auto ok = unfilter(line[0], row, prev, row_bytes, bpp, static_cast<int>(y)); !ok) return ok;
    prev = row;
    std::uint8_t* o = pixels.data() + y * width * channels;
    switch (h.color_type) {
      case 0: std::memcpy(o, row, width); break;
      case 4:
        for (std::size_t x = 0; x < width; ++x) o[x] = row[2 * x];
        break;
      case 2:
      case 6:
        if (channels == 1) {
          for (std::size_t x = 0; x < width; ++x) o[x] = grey_of(row[bpp * x], row[bpp * x + 1], row[bpp * x + 2]);
        } else {
          for (std::size_t x = 0; x < width; ++x) {
            o[3 * x] = row[bpp * x + 2];
            o[3 * x + 1] = row[bpp * x + 1];
            o[3 * x + 2] = row[bpp * x];
          }
        }
        break;
      case 3:
        for (std::size_t x = 0; x < width; ++x) {
          const std::uint8_t index = row[x];
          if (index >= palette_size) {
            return fail(Errc::io, fmt::format("PNG corrupt: pixel ({}, {}) has palette index {}, the palette has {} entries", x, y, index, palette_size));
          }
          if (channels == 1) {
            o[x] = palette_grey[index];
          } else {
            o[3 * x] = palette[index][2];
            o[3 * x + 1] = palette[index][1];
            o[3 * x + 2] = palette[index][0];
          }
        }
        break;
      default: break;
    }
  }
  return {};
}

}  // namespace ignav::io
