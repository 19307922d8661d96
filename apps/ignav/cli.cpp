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
    case Errc::timeout:
    case Errc::cancelled: return kInternal;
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




}  // namespace ignav::cli
