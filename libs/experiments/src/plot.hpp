// SPDX-License-Identifier: BSD-3-Clause
// A line plot as a PNG (OpenCV's drawing): series of (x, y) points with a legend, axes with ticks,
// the x ticks at given positions with given labels (numbers or names, such as vertebrae).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::experiments::detail {

struct PlotSeries {
  std::string name;
  std::array<int, 3> bgr{200, 60, 30};
  std::vector<double> x, y;
  bool markers = true;
};

struct LinePlot {
  std::string x_label, y_label, title;
  std::vector<double> x_ticks;
  std::vector<std::string> x_tick_labels;  ///< one per tick; empty: the numbers
  double y_min = 0.0;
  double y_max = 0.0;                      ///< 0: 10 % above the largest value
};

[[nodiscard]] Result<void> write_line_plot(const std::filesystem::path& path, const LinePlot& plot, const std::vector<PlotSeries>& series);

}  // namespace ignav::experiments::detail
