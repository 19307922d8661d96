// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/volume_io.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "itk_adapter.hpp"
#include "metaimage.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

std::optional<itk_adapter::FileFormat> format_of(const std::filesystem::path& path) {
  const std::string s = detail::suffix(path);
  if (s == ".nrrd" || s == ".nhdr") return itk_adapter::FileFormat::nrrd;
  if (s == ".mha" || s == ".mhd") return itk_adapter::FileFormat::metaimage;
  if (s == ".nii" || s == ".nii.gz") return itk_adapter::FileFormat::nifti;
  return std::nullopt;
}

Volume from_plain(itk_adapter::PlainVolume&& plain) {
  Volume v;
  v.dimensions = plain.dimensions;
  for (int d = 0; d < 3; ++d) {
    v.spacing_mm(d) = plain.spacing[static_cast<std::size_t>(d)];
    v.origin_lps_mm(d) = plain.origin[static_cast<std::size_t>(d)];
    for (int c = 0; c < 3; ++c) v.direction(d, c) = plain.direction[static_cast<std::size_t>(d * 3 + c)];
  }
  v.voxels = std::move(plain.voxels);
  v.stored_type = plain.stored_type;
  return v;
}

Result<void> check_voxels(const Volume& v) {
  const auto bad = std::find_if(v.voxels.begin(), v.voxels.end(), [](float x) { return !std::isfinite(x); });
  if (bad != v.voxels.end()) {
    const auto index = static_cast<std::size_t>(bad - v.voxels.begin());
    const auto count = std::count_if(v.voxels.begin(), v.voxels.end(), [](float x) { return !std::isfinite(x); });
    const std::size_t i = index % v.dimensions[0];
    const std::size_t j = (index / v.dimensions[0]) % v.dimensions[1];
    const std::size_t k = index / (v.dimensions[0] * v.dimensions[1]);
    return fail(Errc::invalid_argument, fmt::format("{} voxels are NaN or Inf, the first at (i, j, k) = ({}, {}, {})",
                                                    count, i, j, k));
  }
  if (!v.spacing_mm.allFinite() || (v.spacing_mm.array() <= 0).any()) {
    return fail(Errc::invalid_argument, fmt::format("spacing ({}, {}, {}) mm must be finite and positive",
                                                    v.spacing_mm.x(), v.spacing_mm.y(), v.spacing_mm.z()));
  }
  if (!v.origin_lps_mm.allFinite() || !v.direction.allFinite() || std::abs(v.direction.determinant()) < 1e-6) {
    return fail(Errc::invalid_argument, "origin or direction is NaN, Inf or degenerate");
  }
  return {};
}

/// MetaIO accepts short uncompressed data with only a message on stderr; check the size first.
Result<void> check_metaimage_size(const std::filesystem::path& path) {
  auto bytes = detail::read_file(path);
  if (!bytes) return std::unexpected(bytes.error());
  std::size_t pos = 0;
  std::size_t voxels = 1, element = 0, channels = 1;
  bool compressed = false;
  while (pos < bytes->size()) {
    const auto end = bytes->find('\n', pos);
    if (end == std::string::npos) return fail(Errc::io, "MetaImage header is truncated (no ElementDataFile line)");
    const std::string_view line(bytes->data() + pos, end - pos);
    pos = end + 1;
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    const std::string_view key = detail::trim(line.substr(0, eq));
    const std::string_view value = detail::trim(line.substr(eq + 1));
    if (key == "DimSize") {
      auto dims = detail::parse_numbers(value);
      if (!dims) return fail(Errc::invalid_argument, fmt::format("DimSize '{}' is not a list of numbers", value));
      for (double d : *dims) voxels *= static_cast<std::size_t>(std::max(0.0, d));
    } else if (key == "ElementType") {
      const auto type = detail::met_type(value);
      element = type ? size_of(*type) : 0;
    } else if (key == "ElementNumberOfChannels") {
      channels = static_cast<std::size_t>(detail::parse_int(value).value_or(1));
    } else if (key == "CompressedData") {
      compressed = detail::iequals(value, "True");
    } else if (key == "ElementDataFile") {
      if (element == 0) return {};  // ITK names the odd types
      const std::size_t need = voxels * element * channels;
      if (compressed) {
        // MetaIO reports a cut or garbled stream only on stderr and returns what it has: inflate
        // it all here and compare with the header.
        std::string external;
        std::string_view data(bytes->data() + pos, bytes->size() - pos);
        if (value != "LOCAL") {
          auto raw = detail::read_file(path.parent_path() / std::string(value));
          if (!raw) return fail(raw.error(), "the compressed data file: ");
          external = std::move(*raw);
          data = external;
        }
        auto inflated = detail::inflate_all(data, 0);
        if (!inflated) return std::unexpected(inflated.error());
        if (inflated->size != need)
          return fail(Errc::io, fmt::format("the compressed image data inflates to {} bytes, but DimSize and ElementType say {}", inflated->size, need));
        return {};
      }
      std::size_t have = bytes->size() - pos;
      if (value != "LOCAL") {
        std::error_code ec;
        const auto raw = path.parent_path() / std::string(value);
        have = std::filesystem::exists(raw, ec) ? static_cast<std::size_t>(std::filesystem::file_size(raw, ec)) : 0;
      }
      if (have < need) {
        return fail(Errc::io, fmt::format("image data is truncated: {} bytes expected, {} present", need, have));
      }
      return {};
    }
  }
  return fail(Errc::io, "MetaImage header is truncated (no ElementDataFile line)");
}

/// teem reads a gzip-encoded NRRD without checking the stream's end (its CRC), so a garbled one can
/// read as valid: inflate the data whole here (attached, or one detached file) and compare its size
/// with sizes and type. Encodings other than gzip, and layouts this does not follow (byte skips,
/// lists of data files), are left to teem.
Result<void> check_nrrd_compressed(const std::filesystem::path& path) {
  // The header alone first (a raw NRRD, the common kind, is not read twice); the whole file only
  // when its data is attached gzip.
  constexpr std::size_t kHeaderBytes = 1u << 20;
  auto bytes = detail::read_prefix(path, kHeaderBytes);
  if (!bytes) return std::unexpected(bytes.error());
  std::size_t pos = 0;
  std::uint64_t voxels = 1;
  std::size_t element = 0;
  std::string encoding = "raw", data_file;
  while (true) {
    const auto end = bytes->find('\n', pos);
    if (end == std::string::npos) return {};  // teem reports a cut header
    std::string_view line(bytes->data() + pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) break;
    if (line.front() == '#' || line.find(":=") != std::string_view::npos) continue;
    const auto colon = line.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view key = detail::trim(line.substr(0, colon));
    const std::string_view value = detail::trim(line.substr(colon + 1));
    if (key == "sizes") {
      auto sizes = detail::parse_numbers(value);
      if (!sizes) return {};
      for (const double n : *sizes) voxels *= static_cast<std::uint64_t>(std::max(0.0, n));
    } else if (key == "type") {
      const auto type = detail::nrrd_type(value);
      element = type ? size_of(*type) : 0;
    } else if (key == "encoding") {
      encoding = std::string(value);
    } else if (key == "data file" || key == "datafile") {
      data_file = std::string(value);
    } else if (key == "byte skip" || key == "byteskip" || key == "line skip" || key == "lineskip") {
      return {};
    }
  }
  if ((encoding != "gzip" && encoding != "gz") || element == 0 || data_file.find(' ') != std::string::npos || data_file == "LIST") return {};
  if (data_file.empty() && bytes->size() == kHeaderBytes) {
    auto whole = detail::read_file(path);
    if (!whole) return std::unexpected(whole.error());
    bytes = std::move(whole);
  }
  std::string external;
  std::string_view data(bytes->data() + pos, bytes->size() - pos);
  if (!data_file.empty()) {
    auto raw = detail::read_file(path.parent_path() / data_file);
    if (!raw) return fail(raw.error(), "the NRRD's data file: ");
    external = std::move(*raw);
    data = external;
  }
  auto inflated = detail::inflate_all(data, 0);
  if (!inflated) return std::unexpected(inflated.error());
  if (inflated->size != voxels * element)
    return fail(Errc::io, fmt::format("the gzip data inflates to {} bytes, but sizes and type say {}", inflated->size, voxels * element));
  return {};
}

/// ITK's NIfTI reader takes short files, a NaN or zero pixdim and a wrong magic (it then reads the
/// file as Analyze 7.5, losing the origin) without an error, so the header is checked here first,
/// and the whole data is inflated for .nii.gz: its size must be what the header implies.
Result<void> check_nifti(const std::filesystem::path& path) {
  std::string header;
  std::uint64_t size = 0;
  if (detail::suffix(path) == ".nii.gz") {
    auto file = detail::read_file(path);
    if (!file) return std::unexpected(file.error());
    auto inflated = detail::inflate_all(*file, 544);
    if (!inflated) return std::unexpected(inflated.error());
    header = std::move(inflated->bytes);
    size = inflated->size;
  } else {  // the header and the file's size: the voxels are ITK's to read
    auto head = detail::read_prefix(path, 544);
    if (!head) return std::unexpected(head.error());
    header = std::move(*head);
    std::error_code ec;
    size = std::filesystem::file_size(path, ec);
    if (ec) return fail(Errc::io, fmt::format("cannot tell its size: {}", ec.message()));
  }
  const std::string_view b(header);
  const auto load = [&](std::size_t offset, std::size_t bytes, bool swap) -> std::int64_t {
    char v[8] = {};
    std::memcpy(v, b.data() + offset, bytes);
    if (swap) std::reverse(v, v + bytes);
    if (bytes == 2) { std::int16_t x; std::memcpy(&x, v, 2); return x; }
    if (bytes == 4) { std::int32_t x; std::memcpy(&x, v, 4); return x; }
    std::int64_t x;
    std::memcpy(&x, v, 8);
    return x;
  };
  const auto real = [&](std::size_t offset, std::size_t bytes, bool swap) -> double {
    const std::int64_t raw = load(offset, bytes, swap);
    if (bytes == 4) {
      const auto bits = static_cast<std::int32_t>(raw);
      float f;
      std::memcpy(&f, &bits, 4);
      return f;
    }
    double d;
    std::memcpy(&d, &raw, 8);
    return d;
  };
  if (b.size() < 348) return fail(Errc::io, fmt::format("NIfTI header is truncated: {} of 348 bytes", b.size()));
  std::int32_t header_size = static_cast<std::int32_t>(load(0, 4, false));
  const bool swap = header_size != 348 && header_size != 540;
  if (swap) header_size = static_cast<std::int32_t>(load(0, 4, true));
  std::uint64_t voxels = 1;
  std::int64_t bitpix = 0, ndim = 0;
  double offset = 0;
  std::array<double, 3> pixdim{};
  const auto printable = [](std::string_view m) {
    std::string out;
    for (const char c : m) out += std::isprint(static_cast<unsigned char>(c)) ? std::string(1, c) : fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    return out;
  };
  if (header_size == 348) {
    if (b.substr(344, 4) != std::string_view("n+1\0", 4))
      return fail(Errc::io, fmt::format("not a single-file NIfTI-1: the magic at byte 344 is '{}', expected 'n+1' (an Analyze 7.5 file, or a "
                                        "corrupt header)",
                                        printable(b.substr(344, 4))));
    ndim = load(40, 2, swap);
    if (ndim < 1 || ndim > 7) return fail(Errc::invalid_argument, fmt::format("NIfTI dim[0] = {} is not 1..7", ndim));
    for (std::int64_t d = 1; d <= ndim; ++d) voxels *= static_cast<std::uint64_t>(std::max<std::int64_t>(1, load(40 + 2 * static_cast<std::size_t>(d), 2, swap)));
    bitpix = load(72, 2, swap);
    for (std::size_t d = 0; d < 3; ++d) pixdim[d] = real(80 + 4 * d, 4, swap);
    offset = real(108, 4, swap);
  } else if (header_size == 540) {
    if (b.size() < 540) return fail(Errc::io, "NIfTI-2 header is truncated");
    if (b.substr(4, 4) != std::string_view("n+2\0", 4))
      return fail(Errc::io, fmt::format("not a single-file NIfTI-2: the magic at byte 4 is '{}', expected 'n+2'", printable(b.substr(4, 4))));
    ndim = load(16, 8, swap);
    if (ndim < 1 || ndim > 7) return fail(Errc::invalid_argument, fmt::format("NIfTI dim[0] = {} is not 1..7", ndim));
    for (std::int64_t d = 1; d <= ndim; ++d) voxels *= static_cast<std::uint64_t>(std::max<std::int64_t>(1, load(16 + 8 * static_cast<std::size_t>(d), 8, swap)));
    bitpix = load(14, 2, swap);
    for (std::size_t d = 0; d < 3; ++d) pixdim[d] = real(112 + 8 * d, 8, swap);
    offset = static_cast<double>(load(168, 8, swap));
  } else {
    return fail(Errc::io, fmt::format("not a NIfTI file: header size field is {}, expected 348 or 540", header_size));
  }
  for (std::size_t d = 0; d < static_cast<std::size_t>(std::min<std::int64_t>(ndim, 3)); ++d)
    if (!std::isfinite(pixdim[d]) || pixdim[d] <= 0)
      return fail(Errc::invalid_argument, fmt::format("NIfTI pixdim[{}] = {} is not a voxel size: expected a finite spacing above 0 mm", d + 1, pixdim[d]));
  if (bitpix <= 0 || bitpix % 8 != 0) return fail(Errc::invalid_argument, fmt::format("NIfTI bitpix = {} is not a whole number of bytes", bitpix));
  if (!std::isfinite(offset) || offset < 0) return fail(Errc::invalid_argument, fmt::format("NIfTI vox_offset = {} is not a byte offset", offset));
  const double need = offset + static_cast<double>(voxels) * static_cast<double>(bitpix) / 8.0;
  if (static_cast<double>(size) < need) {
    return fail(Errc::io, fmt::format("image data is truncated: the header implies {} bytes, the file{} has {}", need,
                                      detail::suffix(path) == ".nii.gz" ? " inflates to" : "", size));
  }
  return {};
}

/// DICOM Part 10 files carry "DICM" after a 128-byte preamble. Files without it (old ACR-NEMA
/// style) are left to GDCM, but only when they are named like DICOM, so that a folder's README or
/// licence is never parsed.
bool looks_like_dicom(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[132] = {};
  in.read(head, sizeof(head));
  if (in.gcount() == sizeof(head) && std::string_view(head + 128, 4) == "DICM") return true;
  const std::string s = detail::suffix(path);
  return (s == ".dcm" || s == ".ima" || s.empty()) && itk_adapter::is_dicom(path.string());
}

/// GDCM reads a slice whose pixel data was cut short with only a warning on stderr. The Pixel Data
/// element (7FE0,0010) declares its length: the file must hold all of it.
Result<void> check_dicom_pixel_data(const std::filesystem::path& path) {
  auto bytes = detail::read_file(path);
  if (!bytes) return std::unexpected(bytes.error());
  const std::string_view b(*bytes);
  const auto le = b.rfind(std::string_view("\xE0\x7F\x10\x00", 4));
  if (le == std::string_view::npos) return fail(Errc::io, "no Pixel Data element (7FE0,0010): not an image, or truncated");
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, b.data() + at, 4);
    return v;
  };
  if (le + 8 > b.size()) return fail(Errc::io, "the file is truncated inside the Pixel Data header");
  const bool explicit_vr = std::isupper(static_cast<unsigned char>(b[le + 4])) && std::isupper(static_cast<unsigned char>(b[le + 5]));
  const std::size_t header = explicit_vr ? 12 : 8;
  if (le + header > b.size()) return fail(Errc::io, "the file is truncated inside the Pixel Data header");
  const std::uint32_t length = u32(le + header - 4);
  if (length == 0xFFFFFFFFu) {
    // Encapsulated (compressed) fragments end with a sequence delimitation item.
    if (b.find(std::string_view("\xFE\xFF\xDD\xE0", 4), le) == std::string_view::npos) {
      return fail(Errc::io, "the compressed pixel data has no end (truncated)");
    }
    return {};
  }
  if (le + header + length > b.size()) {
    return fail(Errc::io, fmt::format("pixel data is truncated: {} bytes declared, {} present", length, b.size() - le - header));
  }
  return {};
}

Result<Volume> read_dicom_folder(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.is_regular_file() && looks_like_dicom(entry.path())) files.push_back(entry.path());
  }
  if (files.empty()) return fail(Errc::not_found, fmt::format("{}: the folder holds no DICOM files", folder.string()));

  std::vector<itk_adapter::DicomHeader> headers;
  for (const auto& f : files) {
    // Our completeness check first: GDCM would read a cut slice with only a warning on stderr.
    if (auto ok = check_dicom_pixel_data(f); !ok) return fail(ok.error(), f.filename().string() + ": ");
    auto h = itk_adapter::read_dicom_header(f.string());
    if (!h) return fail(h.error(), f.filename().string() + ": ");
    headers.push_back(std::move(*h));
  }

  // One series only: same SeriesInstanceUID, orientation and slice size.
  std::map<std::string, std::size_t> per_uid;
  for (const auto& h : headers) ++per_uid[h.series_uid];
  if (per_uid.size() > 1) {
    std::string list;
    for (const auto& [uid, count] : per_uid) list += fmt::format("{}'{}' ({} files)", list.empty() ? "" : ", ", uid, count);
    return fail(Errc::invalid_argument,
                fmt::format("{}: mixed series: the folder holds {} series: {}; give a folder with one series",
                            folder.string(), per_uid.size(), list));
  }
  const auto& first = headers.front();
  for (const auto& h : headers) {
    bool same_orientation = true;
    for (std::size_t d = 0; d < 6; ++d) same_orientation &= std::abs(h.orientation[d] - first.orientation[d]) < 1e-4;
    if (!same_orientation || h.size != first.size) {
      return fail(Errc::invalid_argument,
                  fmt::format("mixed series: {} is {}x{} with orientation ({:.4g}), but {} is {}x{} with ({:.4g})",
                              std::filesystem::path(h.file).filename().string(), h.size[0], h.size[1],
                              fmt::join(h.orientation, ", "), std::filesystem::path(first.file).filename().string(),
                              first.size[0], first.size[1], fmt::join(first.orientation, ", ")));
    }
  }

  // Sort along the slice normal (row x column), the DICOM way.
  const Eigen::Vector3d row(first.orientation[0], first.orientation[1], first.orientation[2]);
  const Eigen::Vector3d col(first.orientation[3], first.orientation[4], first.orientation[5]);
  const Eigen::Vector3d normal = row.cross(col).normalized();
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < headers.size(); ++i) {
    const Eigen::Vector3d p(headers[i].position[0], headers[i].position[1], headers[i].position[2]);
    order.emplace_back(normal.dot(p), i);
  }
  std::sort(order.begin(), order.end());

  double spacing_k = 1.0;
  if (order.size() > 1) {
    std::vector<double> gaps;
    for (std::size_t s = 1; s < order.size(); ++s) gaps.push_back(order[s].first - order[s - 1].first);
    std::vector<double> sorted_gaps = gaps;
    std::nth_element(sorted_gaps.begin(), sorted_gaps.begin() + static_cast<long>(sorted_gaps.size() / 2),
                     sorted_gaps.end());
    const double typical = sorted_gaps[sorted_gaps.size() / 2];
    for (std::size_t s = 0; s < gaps.size(); ++s) {
      const auto name = [&](std::size_t k) {
        return std::filesystem::path(headers[order[k].second].file).filename().string();
      };
      if (gaps[s] < 1e-3) {
        return fail(Errc::invalid_argument, fmt::format("duplicate slices: {} and {} are both at {:.4f} mm along the "
                                                        "slice normal",
                                                        name(s), name(s + 1), order[s].first));
      }
      if (std::abs(gaps[s] - typical) > std::max(0.01, 0.01 * typical)) {
        return fail(Errc::invalid_argument,
                    fmt::format("uneven slice spacing: {:.4g} mm between {} (at {:.4f} mm) and {} (at {:.4f} mm), "
                                "but the series is spaced {:.4g} mm; slices are missing or two series are mixed",
                                gaps[s], name(s), order[s].first, name(s + 1), order[s + 1].first, typical));
      }
    }
    spacing_k = (order.back().first - order.front().first) / static_cast<double>(order.size() - 1);
  }

  std::vector<std::string> sorted_files;
  for (const auto& [position, i] : order) sorted_files.push_back(headers[i].file);
  auto plain = itk_adapter::read_dicom_series(sorted_files);
  if (!plain) return fail(plain.error(), folder.string() + ": ");
  Volume v = from_plain(std::move(*plain));
  const auto& lowest = headers[order.front().second];
  v.origin_lps_mm = Eigen::Vector3d(lowest.position[0], lowest.position[1], lowest.position[2]);
  v.direction.col(0) = row;
  v.direction.col(1) = col;
  v.direction.col(2) = normal;
  v.spacing_mm = Eigen::Vector3d(first.pixel_spacing[0], first.pixel_spacing[1], spacing_k);
  // GDCM widens rescaled int16 CT (intercept -1024) to int32; keep the narrowest type that holds it.
  if (v.stored_type == ScalarType::int32 || v.stored_type == ScalarType::uint16) {
    const auto [lo, hi] = std::minmax_element(v.voxels.begin(), v.voxels.end());
    if (lo != v.voxels.end() && *lo >= -32768.0f && *hi <= 32767.0f) v.stored_type = ScalarType::int16;
  }
  return v;
}

}  // namespace

bool is_volume_file(const std::filesystem::path& path) { return format_of(path).has_value(); }

Result<Volume> read_volume(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::not_found, fmt::format("{}: no such file or folder", path.string()));
  Result<Volume> v = [&]() -> Result<Volume> {
    if (std::filesystem::is_directory(path, ec)) return read_dicom_folder(path);
    const auto format = format_of(path);
    if (!format) {
      if (itk_adapter::is_dicom(path.string())) {
        return fail(Errc::invalid_argument,
                    fmt::format("{}: is a single DICOM file; give the folder that holds the series", path.string()));
      }
      return fail(Errc::invalid_argument,
                  fmt::format("{}: unknown volume extension '{}'; expected .nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz "
                              "or a DICOM folder",
                              path.string(), detail::suffix(path)));
    }
    if (*format == itk_adapter::FileFormat::metaimage) {
      if (auto ok = check_metaimage_size(path); !ok) return fail(ok.error(), path.string() + ": ");
    }
    if (*format == itk_adapter::FileFormat::nifti) {
      if (auto ok = check_nifti(path); !ok) return fail(ok.error(), path.string() + ": ");
    }
    if (*format == itk_adapter::FileFormat::nrrd) {
      if (auto ok = check_nrrd_compressed(path); !ok) return fail(ok.error(), path.string() + ": ");
    }
    auto plain = itk_adapter::read_image(path.string(), *format);
    if (!plain) return fail(plain.error(), path.string() + ": ");
    return from_plain(std::move(*plain));
  }();
  if (!v) return v;
  if (auto ok = check_voxels(*v); !ok) return fail(ok.error(), path.string() + ": ");
  return v;
}

Result<void> write_volume(const std::filesystem::path& path, const Volume& volume, const VolumeWriteOptions& options) {
  const auto format = format_of(path);
  if (!format) {
    return fail(Errc::invalid_argument, fmt::format("{}: cannot write volumes as '{}'; use .nrrd, .mha, .nii or .nii.gz",
                                                    path.string(), detail::suffix(path)));
  }
  if (volume.voxels.size() != volume.voxel_count() || volume.voxel_count() == 0) {
    return fail(Errc::invalid_argument, fmt::format("volume is {}x{}x{} but holds {} voxels", volume.dimensions[0],
                                                    volume.dimensions[1], volume.dimensions[2], volume.voxels.size()));
  }
  if (auto ok = check_voxels(volume); !ok) return ok;
  itk_adapter::PlainVolume plain;
  plain.dimensions = volume.dimensions;
  for (int d = 0; d < 3; ++d) {
    plain.spacing[static_cast<std::size_t>(d)] = volume.spacing_mm(d);
    plain.origin[static_cast<std::size_t>(d)] = volume.origin_lps_mm(d);
    for (int c = 0; c < 3; ++c) plain.direction[static_cast<std::size_t>(d * 3 + c)] = volume.direction(d, c);
  }
  plain.voxels = volume.voxels;
  plain.stored_type = volume.stored_type;
  if (options.two_dimensional) {
    if (volume.dimensions[2] != 1)
      return fail(Errc::invalid_argument, fmt::format("{}: a 2D image needs one slice, not {}", path.string(), volume.dimensions[2]));
    plain.file_dimensions = 2;
  }
  const bool compress = options.compress || detail::suffix(path) == ".nii.gz";
  // ITK writes into a folder of its own beside the path, under the final name (a detached header
  // names its data file by it), and what it wrote is checked as a reader would before each file is
  // renamed into place, the header last: a write cut short never leaves a file at the path.
  std::error_code ec;
  const auto folder = detail::temporary_sibling(path);
  if (!std::filesystem::create_directory(folder, ec))
    return fail(Errc::io, fmt::format("{}: cannot write beside it ({}): {}", path.string(), folder.string(), ec ? ec.message() : "it exists"));
  const auto discard = [&](const Error& why) {
    std::filesystem::remove_all(folder, ec);
    return fail(why, path.string() + ": ");
  };
  const auto inside = folder / path.filename();
  if (auto ok = itk_adapter::write_image(inside.string(), *format, plain, compress); !ok) return discard(ok.error());
  if (*format == itk_adapter::FileFormat::nifti) {
    if (auto ok = check_nifti(inside); !ok) return discard({Errc::io, "the written file is incomplete (" + ok.error().message + ")"});
  } else if (*format == itk_adapter::FileFormat::metaimage) {
    if (auto ok = check_metaimage_size(inside); !ok) return discard({Errc::io, "the written file is incomplete (" + ok.error().message + ")"});
  } else if (*format == itk_adapter::FileFormat::nrrd) {
    if (auto ok = check_nrrd_compressed(inside); !ok) return discard({Errc::io, "the written file is incomplete (" + ok.error().message + ")"});
  }
  std::vector<std::filesystem::path> written;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
    if (entry.path().filename() != path.filename()) written.push_back(entry.path());
  written.push_back(inside);
  for (const auto& file : written) {
    if (auto ok = detail::commit_partial(file, (path.has_parent_path() ? path.parent_path() : std::filesystem::path(".")) / file.filename()); !ok)
      return discard(ok.error());
  }
  std::filesystem::remove(folder, ec);
  return {};
}

}  // namespace ignav::io
