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

Result<std::pair<int, int>> parse_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 16 || h < 16 || w > 8192 || h > 8192) {
    return fail(Errc::invalid_argument, fmt::format("--size '{}' must be WIDTHxHEIGHT in pixels, e.g. 640x480", text));
  }
  return std::pair{w, h};
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)))];
}

nlohmann::json json_xyz(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

}  // namespace ignav::cli
