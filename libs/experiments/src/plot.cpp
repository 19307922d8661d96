// SPDX-License-Identifier: BSD-3-Clause
#include "plot.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ignav::experiments::detail {

Result<void> write_line_plot(const std::filesystem::path& path, const LinePlot& p, const std::vector<PlotSeries>& series) {
  const int W = 960, H = 620, left = 80, right = 230, top = 70, bottom = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x_lo = 1e300, x_hi = -1e300, y_hi = p.y_max;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      if (p.y_max <= 0 && std::isfinite(s.y[i])) y_hi = std::max(y_hi, 1.1 * s.y[i]);
    }
  for (const double t : p.x_ticks) {
    x_lo = std::min(x_lo, t);
    x_hi = std::max(x_hi, t);
  }
  if (!(x_hi > x_lo)) x_hi = x_lo + 1;
  if (!(y_hi > p.y_min)) y_hi = p.y_min + 1;
  const auto X = [&](double x) { return left + static_cast<int>(std::lround((x - x_lo) / (x_hi - x_lo) * (W - left - right))); };
  const auto Y = [&](double y) { return H - bottom - static_cast<int>(std::lround((std::clamp(y, p.y_min, y_hi) - p.y_min) / (y_hi - p.y_min) * (H - top - bottom))); };
  const cv::Scalar axis(60, 60, 60);
  const auto text = [&](const std::string& s, cv::Point at, double size = 0.45) { cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, size, axis, 1, cv::LINE_AA); };
  cv::line(img, {left, H - bottom}, {W - right, H - bottom}, axis, 1, cv::LINE_AA);
  cv::line(img, {left, H - bottom}, {left, top}, axis, 1, cv::LINE_AA);
  for (std::size_t k = 0; k < p.x_ticks.size(); ++k) {
    const int x = X(p.x_ticks[k]);
    cv::line(img, {x, H - bottom}, {x, H - bottom + 5}, axis);
    text(k < p.x_tick_labels.size() ? p.x_tick_labels[k] : fmt::format("{:g}", p.x_ticks[k]), {x - 10, H - bottom + 22});
  }
  for (int k = 0; k <= 5; ++k) {
    const double v = p.y_min + (y_hi - p.y_min) * k / 5;
    cv::line(img, {left - 5, Y(v)}, {left, Y(v)}, axis);
    text(fmt::format("{:.2f}", v), {left - 62, Y(v) + 5});
  }
  text(p.x_label, {left + (W - left - right) / 2 - 80, H - 25}, 0.55);
  text(p.y_label, {left - 60, top - 12}, 0.55);
  text(p.title, {left - 60, 24}, 0.6);
  int legend_y = top + 10;
  for (const auto& s : series) {
    const cv::Scalar colour(s.bgr[0], s.bgr[1], s.bgr[2]);
    for (std::size_t i = 0; i + 1 < s.x.size() && i + 1 < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && std::isfinite(s.y[i + 1])) cv::line(img, {X(s.x[i]), Y(s.y[i])}, {X(s.x[i + 1]), Y(s.y[i + 1])}, colour, 2, cv::LINE_AA);
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
        if (std::isfinite(s.y[i])) cv::circle(img, {X(s.x[i]), Y(s.y[i])}, 4, colour, cv::FILLED, cv::LINE_AA);
    cv::line(img, {W - right + 15, legend_y}, {W - right + 45, legend_y}, colour, 2, cv::LINE_AA);
    text(s.name, {W - right + 52, legend_y + 5});
    legend_y += 24;
  }
  try {
    if (!cv::imwrite(path.string(), img)) return fail(Errc::io, fmt::format("{}: could not write the plot", path.string()));
  } catch (const cv::Exception& e) {
    return fail(Errc::io, fmt::format("{}: {}", path.string(), e.what()));
  }
  return {};
}

}  // namespace ignav::experiments::detail
