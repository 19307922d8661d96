// SPDX-License-Identifier: BSD-3-Clause
#include "cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ignav/core/frame_graph.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/transform_io.hpp"

namespace ignav::cli {

void add_common(CLI::App& command, Common& common) {
  command.add_flag("--json", common.json, "print one JSON object on stdout");
  command.add_flag("-q,--quiet", common.quiet, "no progress bar and no summary (errors still go to stderr)");
}

int report(std::string_view command, const Error& error) {
  fmt::print(stderr, "ignav {}: {}\n", command, error.message);
  switch (error.code) {
    case Errc::invalid_argument:
    case Errc::ill_conditioned:
    case Errc::not_found:
    case Errc::io: return kBadInput;
    case Errc::device:
    case Errc::protocol:
    case Errc::timeout: return kInternal;
  }
  return kInternal;
}

void print_json(const nlohmann::json& object) { fmt::print("{}\n", object.dump(2)); }

ProgressBar::ProgressBar(std::string label, const Common& common)
    : label_(std::move(label)), enabled_(!common.quiet && !common.json && isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && last_percent_ >= 0) fmt::print(stderr, "\n");
}

void ProgressBar::update(double fraction) {
  if (!enabled_) return;
  const int percent = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * 100.0);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  constexpr int kWidth = 30;
  const int filled = percent * kWidth / 100;
  fmt::print(stderr, "\r{} [{}{}] {:3d}%", label_, std::string(static_cast<std::size_t>(filled), '#'),
             std::string(static_cast<std::size_t>(kWidth - filled), ' '), percent);
  std::fflush(stderr);
}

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

nlohmann::json to_json_row_major(const Eigen::Matrix4d& T) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 16; ++i) out.push_back(T(i / 4, i % 4));
  return out;
}

Result<void> write_json_file(const std::filesystem::path& path, const nlohmann::json& doc) {
  std::ofstream out(path);
  out << doc.dump(2) << "\n";
  out.close();
  if (!out) return fail(Errc::io, fmt::format("{}: cannot write", path.string()));
  return {};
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

CLI::Validator finite_range(double lo, double hi, bool lo_open) {
  const std::string range = fmt::format("{}{:g} to {:g}", lo_open ? "above " : "", lo, hi);
  return CLI::Validator(
      [lo, hi, lo_open, range](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo))
          return fmt::format("'{}' is not a number from {}", text, range);
        return {};
      },
      "NUMBER " + range, "finite_range");
}

void refuse_non_finite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() + text.size() && !std::isfinite(v)) return fmt::format("'{}' is not a finite number", text);
        return {};  // anything else is CLI11's to convert, or refuse
      },
      "", "finite");
  for (CLI::Option* option : app.get_options())
    if (option->get_type_name().find("FLOAT") != std::string::npos) option->check(finite);
  for (CLI::App* sub : app.get_subcommands({})) refuse_non_finite_numbers(*sub);
}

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

/// Poses from 4x4 text (a file or a folder of them) or from a PLUS recording, where the named
/// transform may be stored directly or follow through the frame graph from those that are.
Result<LoadedPoses> load_poses(const std::filesystem::path& path, const std::string& transform) {
  auto kind = detect_kind(path);
  if (!kind) return std::unexpected(kind.error());
  LoadedPoses out;
  if (*kind == FileKind::recording) {
    auto sequence = io::read_sequence(path);
    if (!sequence) return std::unexpected(sequence.error());
    const auto names = sequence->transform_names();
    out.transform = transform;
    if (out.transform.empty()) {
      if (names.size() != 1) {
        return fail(Errc::invalid_argument, fmt::format("{} holds {} transforms ({}); say which with --transform, e.g. "
                                                        "--transform StylusToReference",
                                                        path.string(), names.size(), fmt::join(names, ", ")));
      }
      out.transform = names.front();
    }
    const auto wanted = parse_wire_name(out.transform);
    if (!wanted) return fail(Errc::invalid_argument, fmt::format("--transform '{}' is not a wire name like StylusToReference", out.transform));
    for (const auto& frame : sequence->frames) {
      FrameGraph graph;
      for (const auto& [name, t] : frame.transforms) {
        if (t.status != ToolStatus::ok) continue;
        auto rigid = to_rigid(t.T);
        if (!rigid) continue;
        (void)graph.set(name, *rigid);
      }
      auto found = graph.get(out.transform);
      if (!found) {
        ++out.skipped;
        continue;
      }
      out.poses.push_back(found->T_to_from);
      out.timestamps_s.push_back(frame.timestamp_s);
    }
    if (out.poses.empty()) {
      return fail(Errc::not_found, fmt::format("{}: no frame gives {} (transforms recorded: {})", path.string(), out.transform,
                                               fmt::join(names, ", ")));
    }
    return out;
  }
  if (*kind != FileKind::transforms) {
    return fail(Errc::invalid_argument, fmt::format("{} holds {}, not poses (4x4 matrices or a PLUS recording)", path.string(),
                                                    to_string(*kind)));
  }
  if (!transform.empty()) return fail(Errc::invalid_argument, "--transform applies to a PLUS recording, not to a matrix file");
  auto matrices = io::read_matrices(path);
  if (!matrices) return std::unexpected(matrices.error());
  for (std::size_t i = 0; i < matrices->size(); ++i) {
    auto rigid = to_rigid((*matrices)[i]);
    if (!rigid) return fail(Errc::invalid_argument, fmt::format("{}: matrix {}: {}", path.string(), i, rigid.error().message));
    out.poses.push_back(*rigid);
    out.timestamps_s.push_back(static_cast<double>(i));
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

Result<Rigid3> read_rigid_file(const std::filesystem::path& path, std::string_view option) {
  auto m = io::read_matrices(path);
  if (!m) return std::unexpected(m.error());
  if (m->size() != 1) return fail(Errc::invalid_argument, fmt::format("{} {}: {} matrices, expected one 4x4", option, path.string(), m->size()));
  auto rigid = to_rigid(m->front());
  if (!rigid) return fail(Errc::invalid_argument, fmt::format("{} {}: {}", option, path.string(), rigid.error().message));
  return *rigid;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)))];
}

Result<Eigen::Vector3d> read_tip(const std::filesystem::path& path) {
  if (path.extension() == ".json") {
    std::ifstream in(path);
    if (!in) return fail(Errc::not_found, fmt::format("{}: cannot open", path.string()));
    nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
    if (doc.is_discarded()) return fail(Errc::invalid_argument, fmt::format("{}: not JSON", path.string()));
    const nlohmann::json* p = doc.contains("p_tool_tip_mm") ? &doc["p_tool_tip_mm"] : nullptr;
    if (p == nullptr || !p->is_array() || p->size() != 3 || !(*p)[0].is_number() || !(*p)[1].is_number() || !(*p)[2].is_number()) {
      return fail(Errc::invalid_argument, fmt::format("{}: no p_tool_tip_mm [x, y, z] (write it with ignav calibrate pivot -o tip.json)",
                                                      path.string()));
    }
    return Eigen::Vector3d((*p)[0].get<double>(), (*p)[1].get<double>(), (*p)[2].get<double>());
  }
  auto matrices = io::read_matrices(path);
  if (!matrices) return std::unexpected(matrices.error());
  if (matrices->size() != 1) {
    return fail(Errc::invalid_argument, fmt::format("{}: {} matrices; the tip is one 4x4 StylusTipToStylus", path.string(), matrices->size()));
  }
  return Eigen::Vector3d(matrices->front().block<3, 1>(0, 3));
}

nlohmann::json json_xyz(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

}  // namespace ignav::cli
