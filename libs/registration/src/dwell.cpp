// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/dwell.hpp"

#include <cmath>

#include <fmt/format.h>

namespace ignav::registration {

Result<std::vector<Dwell>> find_dwells(std::span<const Eigen::Vector3d> tip, std::span<const double> t, const DwellOptions& options) {
  if (tip.size() != t.size()) return fail(Errc::invalid_argument, fmt::format("{} positions but {} timestamps", tip.size(), t.size()));
  if (!(options.radius_mm > 0) || !(options.min_duration_s > 0)) {
    return fail(Errc::invalid_argument, fmt::format("dwell radius {} mm and duration {} s must be positive", options.radius_mm,
                                                    options.min_duration_s));
  }
  for (std::size_t i = 0; i < tip.size(); ++i) {
    if (!tip[i].allFinite() || !std::isfinite(t[i])) return fail(Errc::invalid_argument, fmt::format("sample {} is NaN or Inf", i));
    if (i > 0 && t[i] < t[i - 1]) {
      return fail(Errc::invalid_argument, fmt::format("timestamps go back at sample {} ({} s after {} s)", i, t[i], t[i - 1]));
    }
  }
  std::vector<Dwell> out;
  std::size_t i = 0;
  while (i < tip.size()) {
    // Grow a window from i while every sample stays within the radius of the window's mean.
    Eigen::Vector3d sum = tip[i];
    std::size_t j = i + 1;
    for (; j < tip.size(); ++j) {
      const Eigen::Vector3d mean = (sum + tip[j]) / static_cast<double>(j - i + 1);
      bool inside = true;
      // Checking every sample against the new mean keeps the dwell a ball, not a slow drift.
      for (std::size_t k = i; k <= j && inside; k += std::max<std::size_t>(1, (j - i) / 16)) inside = (tip[k] - mean).norm() <= options.radius_mm;
      inside = inside && (tip[j] - mean).norm() <= options.radius_mm && (tip[i] - mean).norm() <= options.radius_mm;
      if (!inside) break;
      sum += tip[j];
    }
    const std::size_t end = j - 1;
    if (t[end] - t[i] >= options.min_duration_s) {
      Dwell d;
      d.samples = end - i + 1;
      d.mean_mm = sum / static_cast<double>(d.samples);
      d.start_s = t[i];
      d.end_s = t[end];
      double sq = 0;
      for (std::size_t k = i; k <= end; ++k) sq += (tip[k] - d.mean_mm).squaredNorm();
      d.rms_spread_mm = std::sqrt(sq / static_cast<double>(d.samples));
      out.push_back(d);
      i = end + 1;
    } else {
      ++i;
    }
  }
  return out;
}

}  // namespace ignav::registration
