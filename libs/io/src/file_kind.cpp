// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/file_kind.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace ignav::io {

std::string_view to_string(FileKind kind) {
  switch (kind) {
    case FileKind::volume: return "volume";
    case FileKind::mesh: return "mesh";
    case FileKind::points: return "points";
    case FileKind::transforms: return "transforms";
    case FileKind::recording: return "recording";
    case FileKind::camera: return "camera";
    case FileKind::tools: return "tools";
  }
  return "unknown";
}

namespace {

std::string lower_name(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  return name;
}

std::string head_of(const std::filesystem::path& path, std::size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string out(bytes, '\0');
  in.read(out.data(), static_cast<std::streamsize>(bytes));
  out.resize(static_cast<std::size_t>(in.gcount()));
  return out;
}

}  // namespace

Result<FileKind> detect_kind(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::not_found, fmt::format("{}: no such file or folder", path.string()));
  if (std::filesystem::is_directory(path, ec)) {
    // A folder is a DICOM series, or a folder of 4x4 matrix files.
    for (const auto& entry : std::filesystem::directory_iterator(path)) {
      if (!entry.is_regular_file()) continue;
      const std::string head = head_of(entry.path(), 132);  // a file under 132 bytes (a 4x4 matrix) is no DICOM Part 10 file
      if (head.size() == 132 && head.compare(128, 4, "DICM") == 0) return FileKind::volume;
    }
    return FileKind::transforms;
  }
  const std::string name = lower_name(path);
  const auto ends = [&](std::string_view s) { return name.ends_with(s); };
  if (ends(".igs.mha") || ends(".seq.mha") || ends(".seq.nrrd") || ends(".igs.nrrd") || ends(".igs.mhd")) {
    return FileKind::recording;
  }
  if (ends(".mha") || ends(".mhd") || ends(".nrrd") || ends(".nhdr")) {
    // PLUS sequences share these extensions with volumes: their headers hold per-frame fields.
    return head_of(path, 1 << 16).find("Seq_Frame") != std::string::npos ? FileKind::recording : FileKind::volume;
  }
  if (ends(".nii") || ends(".nii.gz")) return FileKind::volume;
  if (ends(".stl") || ends(".ply") || ends(".vtk") || ends(".obj")) return FileKind::mesh;
  if (ends(".mrk.json") || ends(".fcsv") || ends(".xyz") || ends(".pts") || ends(".csv")) return FileKind::points;
  if (ends(".tfm")) return FileKind::transforms;
  if (ends(".yml") || ends(".yaml")) return FileKind::camera;
  if (ends(".json")) {
    const std::string head = head_of(path, 1 << 16);
    if (head.find("\"markups\"") != std::string::npos) return FileKind::points;
    if (head.find("\"camera_matrix\"") != std::string::npos) return FileKind::camera;
    if (head.find("\"markers\"") != std::string::npos) return FileKind::tools;
    return FileKind::transforms;
  }
  if (ends(".txt")) {
    std::string head = head_of(path, 1 << 14);
    if (head.starts_with("#Insight Transform File")) return FileKind::transforms;
    // Matrices: the first 16 numbers end with the row 0 0 0 1. Anything else is x y z points.
    if (const auto cut = head.rfind('\n'); cut != std::string::npos) head.resize(cut);
    std::string no_comments;
    for (std::size_t start = 0; start < head.size();) {
      const auto end = std::min(head.find('\n', start), head.size());
      const std::string_view line = std::string_view(head).substr(start, end - start);
      no_comments += line.substr(0, line.find('#'));
      no_comments += '\n';
      start = end + 1;
    }
    std::istringstream numbers(no_comments);
    std::vector<double> first;
    std::string token;
    while (first.size() < 16 && numbers >> token) {
      for (std::size_t c = token.find(','); c != std::string::npos; c = token.find(',')) token[c] = ' ';
      std::istringstream parts(token);
      double v = 0;
      while (parts >> v) first.push_back(v);
    }
    const bool matrix = first.size() >= 16 && first[12] == 0 && first[13] == 0 && first[14] == 0 && first[15] == 1;
    if (matrix) return FileKind::transforms;
    // Rows of four numbers are a matrix, however broken (its reader says what is wrong with it);
    // points have three per line (after an optional count line).
    std::istringstream lines(no_comments);
    for (std::string line; std::getline(lines, line);) {
      for (char& c : line)
        if (c == ',') c = ' ';
      std::istringstream parts(line);
      std::size_t count = 0;
      for (double v = 0; parts >> v;) ++count;
      if (count > 1) return count == 4 ? FileKind::transforms : FileKind::points;
    }
    return FileKind::points;
  }
  return fail(Errc::invalid_argument, fmt::format("{}: cannot tell what '{}' holds from its name", path.string(),
                                                  path.extension().string()));
}

std::optional<FileKind> output_kind(const std::filesystem::path& out, FileKind in) {
  const std::string name = lower_name(out);
  const auto ends = [&](std::string_view s) { return name.ends_with(s); };
  if (ends(".igs.mha") || ends(".seq.mha") || ends(".seq.nrrd") || ends(".igs.nrrd")) return FileKind::recording;
  if (ends(".mha") || ends(".nrrd")) return in == FileKind::recording ? FileKind::recording : FileKind::volume;
  if (ends(".mhd") || ends(".nhdr") || ends(".nii") || ends(".nii.gz")) return FileKind::volume;
  if (ends(".stl") || ends(".ply") || ends(".vtk") || ends(".obj")) return FileKind::mesh;
  if (ends(".mrk.json") || ends(".fcsv") || ends(".xyz") || ends(".pts") || ends(".csv")) return FileKind::points;
  if (ends(".tfm")) return FileKind::transforms;
  if (ends(".yml") || ends(".yaml")) return FileKind::camera;
  if (ends(".json")) {
    if (in == FileKind::camera || in == FileKind::tools || in == FileKind::points) return in;
    return FileKind::transforms;
  }
  if (ends(".txt")) return in == FileKind::points ? FileKind::points : FileKind::transforms;
  return std::nullopt;
}

}  // namespace ignav::io
