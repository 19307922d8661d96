// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/png_io.hpp"

#include <cstdlib>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ignav::io {
namespace {

using Bytes = std::vector<std::uint8_t>;

void put32(Bytes& b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
}

void put_chunk(Bytes& file, const std::string& type, const Bytes& data) {
  put32(file, static_cast<std::uint32_t>(data.size()));
  Bytes body(type.begin(), type.end());
  body.insert(body.end(), data.begin(), data.end());
  file.insert(file.end(), body.begin(), body.end());
  put32(file, static_cast<std::uint32_t>(libdeflate_crc32(0, body.data(), body.size())));
}

int paeth_predictor(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
}

/// A PNG written by hand: `samples` is rows of width * channels bytes; row y uses filter y % 5;
/// the zlib stream is split into IDAT chunks of `idat_size` bytes.
Bytes make_png(int width, int height, int color_type, const Bytes& samples, const Bytes& palette = {}, std::size_t idat_size = 997,
               int filter_override = -1) {
  const int channels = color_type == 0 || color_type == 3 ? 1 : color_type == 2 ? 3 : color_type == 4 ? 2 : 4;
  const auto row_bytes = static_cast<std::size_t>(width * channels), bpp = static_cast<std::size_t>(channels);
  Bytes filtered;
  for (int y = 0; y < height; ++y) {
    const int filter = filter_override >= 0 ? filter_override : y % 5;
    filtered.push_back(static_cast<std::uint8_t>(filter));
    const std::uint8_t* row = samples.data() + static_cast<std::size_t>(y) * row_bytes;
    const std::uint8_t* up = y > 0 ? row - row_bytes : nullptr;
    for (std::size_t x = 0; x < row_bytes; ++x) {
      const int a = x >= bpp ? row[x - bpp] : 0, b = up ? up[x] : 0, c = (up && x >= bpp) ? up[x - bpp] : 0;
      const int predicted = filter == 0 ? 0 : filter == 1 ? a : filter == 2 ? b : filter == 3 ? (a + b) / 2 : paeth_predictor(a, b, c);
      filtered.push_back(static_cast<std::uint8_t>(row[x] - predicted));
    }
  }
  libdeflate_compressor* compressor = libdeflate_alloc_compressor(6);
  Bytes stream(libdeflate_zlib_compress_bound(compressor, filtered.size()));
  stream.resize(libdeflate_zlib_compress(compressor, filtered.data(), filtered.size(), stream.data(), stream.size()));
  libdeflate_free_compressor(compressor);

  Bytes file{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  Bytes ihdr;
  put32(ihdr, static_cast<std::uint32_t>(width));
  put32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.insert(ihdr.end(), {8, static_cast<std::uint8_t>(color_type), 0, 0, 0});
  put_chunk(file, "IHDR", ihdr);
  put_chunk(file, "tEXt", Bytes{'C', 'o', 'm', 'm', 'e', 'n', 't', 0, 'h', 'i'});
  if (!palette.empty()) put_chunk(file, "PLTE", palette);
  for (std::size_t at = 0; at < stream.size(); at += idat_size) {
    put_chunk(file, "IDAT", Bytes(stream.begin() + static_cast<std::ptrdiff_t>(at),
                                  stream.begin() + static_cast<std::ptrdiff_t>(std::min(stream.size(), at + idat_size))));
  }
  put_chunk(file, "IEND", {});
  return file;
}

Bytes random_bytes(std::size_t n, unsigned seed, int max = 255) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, max);
  Bytes b(n);
  for (auto& v : b) v = static_cast<std::uint8_t>(u(rng));
  return b;
}

std::uint8_t bt601(int r, int g, int b) { return static_cast<std::uint8_t>((r * 9798 + g * 19235 + b * 3735 + 16384) >> 15); }

TEST(PngDecode, EveryFilterAndColourTypeDecodesToTheSamples) {
  const int w = 37, h = 23;  // odd sizes: no row is a multiple of the vector width
  for (int color_type : {0, 2, 4, 6}) {
    const int channels = color_type == 0 ? 1 : color_type == 2 ? 3 : color_type == 4 ? 2 : 4;
    const Bytes samples = random_bytes(static_cast<std::size_t>(w * h * channels), 10U + static_cast<unsigned>(color_type));
    const Bytes file = make_png(w, h, color_type, samples);
    DecodedImage stored, grey;
    ASSERT_TRUE(decode_png(file, PngPixels::as_stored, stored)) << "colour type " << color_type;
    ASSERT_TRUE(decode_png(file, PngPixels::grey, grey));
    EXPECT_EQ(stored.width, w);
    EXPECT_EQ(stored.height, h);
    ASSERT_EQ(grey.channels, 1);
    for (int i = 0; i < w * h; ++i) {
      const std::uint8_t* s = samples.data() + i * channels;
      if (channels <= 2) {
        ASSERT_EQ(stored.channels, 1);
        ASSERT_EQ(stored.pixels[static_cast<std::size_t>(i)], s[0]) << "colour type " << color_type << " pixel " << i;
        ASSERT_EQ(grey.pixels[static_cast<std::size_t>(i)], s[0]);
      } else {
        ASSERT_EQ(stored.channels, 3);
        for (int c = 0; c < 3; ++c) ASSERT_EQ(stored.pixels[static_cast<std::size_t>(3 * i + c)], s[2 - c]) << "BGR order, pixel " << i;
        ASSERT_EQ(grey.pixels[static_cast<std::size_t>(i)], bt601(s[0], s[1], s[2]));
      }
    }
  }
}

TEST(PngDecode, PaletteImagesMapThroughThePalette) {
  const int w = 19, h = 11;
  const Bytes palette = random_bytes(3 * 40, 3);
  const Bytes indices = random_bytes(static_cast<std::size_t>(w * h), 4, 39);
  DecodedImage stored, grey;
  const Bytes file = make_png(w, h, 3, indices, palette);
  ASSERT_TRUE(decode_png(file, PngPixels::as_stored, stored));
  ASSERT_TRUE(decode_png(file, PngPixels::grey, grey));
  ASSERT_EQ(stored.channels, 3);
  for (int i = 0; i < w * h; ++i) {
    const std::uint8_t* rgb = palette.data() + 3 * indices[static_cast<std::size_t>(i)];
    EXPECT_EQ(stored.pixels[static_cast<std::size_t>(3 * i)], rgb[2]);
    EXPECT_EQ(stored.pixels[static_cast<std::size_t>(3 * i + 2)], rgb[0]);
    EXPECT_EQ(grey.pixels[static_cast<std::size_t>(i)], bt601(rgb[0], rgb[1], rgb[2]));
  }
  // An index past the palette's end is named.
  Bytes bad_indices = indices;
  bad_indices[50] = 40;
  const auto r = decode_png(make_png(w, h, 3, bad_indices, palette), PngPixels::grey, grey);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("palette index 40"), std::string::npos) << r.error().message;
}

TEST(PngDecode, AgreesWithOpenCvOnItsOwnFiles) {
  cv::RNG rng(7);
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4}) {
    cv::Mat image(120, 161, type);
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(image, image, cv::Size(5, 5), 1.5);  // smooth content: the encoder picks varied filters
    for (int level : {1, 9}) {
      std::vector<std::uint8_t> file;
      ASSERT_TRUE(cv::imencode(".png", image, file, {cv::IMWRITE_PNG_COMPRESSION, level}));
      DecodedImage stored, grey;
      ASSERT_TRUE(decode_png(file, PngPixels::as_stored, stored));
      ASSERT_TRUE(decode_png(file, PngPixels::grey, grey));
      cv::Mat bgr = image;
      if (type == CV_8UC4) cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      cv::Mat expected_grey = image;
      if (type != CV_8UC1) cv::cvtColor(bgr, expected_grey, cv::COLOR_BGR2GRAY);
      const cv::Mat ours_stored(stored.height, stored.width, CV_8UC(stored.channels), stored.pixels.data());
      const cv::Mat ours_grey(grey.height, grey.width, CV_8UC1, grey.pixels.data());
      EXPECT_EQ(cv::norm(ours_stored, bgr, cv::NORM_INF), 0.0) << "type " << type << " level " << level;
      EXPECT_EQ(cv::norm(ours_grey, expected_grey, cv::NORM_INF), 0.0) << "type " << type << " level " << level;
    }
  }
}

TEST(PngDecode, HeaderReportsVariantsItDoesNotDecode) {
  cv::Mat deep(8, 9, CV_16UC1, cv::Scalar(1000));
  std::vector<std::uint8_t> file;
  ASSERT_TRUE(cv::imencode(".png", deep, file));
  const auto header = read_png_header(file);
  ASSERT_TRUE(header);
  EXPECT_EQ(header->width, 9);
  EXPECT_EQ(header->height, 8);
  EXPECT_EQ(header->bit_depth, 16);
  EXPECT_FALSE(header->decodable());
  DecodedImage out;
  const auto r = decode_png(file, PngPixels::grey, out);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::invalid_argument);
  EXPECT_NE(r.error().message.find("16-bit"), std::string::npos) << r.error().message;
}

TEST(PngDecode, DamagedFilesAreRefusedWithTheReason) {
  const int w = 30, h = 20;
  const Bytes good = make_png(w, h, 0, random_bytes(static_cast<std::size_t>(w * h), 5));
  DecodedImage out;
  ASSERT_TRUE(decode_png(good, PngPixels::grey, out));

  auto refused = [&](const Bytes& file, Errc code, const std::string& says) {
    const auto r = decode_png(file, PngPixels::grey, out);
    ASSERT_FALSE(r) << says;
    EXPECT_EQ(r.error().code, code) << r.error().message;
    EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  };
  refused(Bytes(good.begin() + 1, good.end()), Errc::io, "signature");
  Bytes flipped = good;
  flipped[good.size() / 2] ^= 0x40U;  // inside an IDAT chunk
  refused(flipped, Errc::io, "CRC");
  refused(make_png(w, h, 0, random_bytes(static_cast<std::size_t>(w * h), 5), {}, 997, 7), Errc::io, "filter type 7");

  Bytes zero_width = make_png(1, 1, 0, Bytes{9});
  zero_width[16 + 3] = 0;  // IHDR width, then its CRC no longer matches: fix it
  const auto crc = static_cast<std::uint32_t>(libdeflate_crc32(0, zero_width.data() + 12, 17));
  for (int k = 0; k < 4; ++k) zero_width[29 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (24 - 8 * k));
  refused(zero_width, Errc::invalid_argument, "0x1");

  // A stream that inflates to fewer rows than the header promises.
  const Bytes short_rows = make_png(w, h - 1, 0, random_bytes(static_cast<std::size_t>(w * (h - 1)), 5));
  Bytes taller = short_rows;
  taller[16 + 7] = static_cast<std::uint8_t>(h);
  const auto crc2 = static_cast<std::uint32_t>(libdeflate_crc32(0, taller.data() + 12, 17));
  for (int k = 0; k < 4; ++k) taller[29 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc2 >> (24 - 8 * k));
  refused(taller, Errc::io, "inflates to");

  // Cut anywhere: an error, never a crash or an image.
  for (std::size_t n = 0; n + 12 < good.size(); n += 7) {
    EXPECT_FALSE(decode_png(std::span<const std::uint8_t>(good.data(), n), PngPixels::grey, out)) << "cut at " << n;
  }
}

}  // namespace
}  // namespace ignav::io
