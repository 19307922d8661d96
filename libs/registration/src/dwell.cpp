// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/dwell.hpp"

#include <algorithm>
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
  // Grow a ball from each start: a sample within the radius of the running mean joins it; one
  // outside counts against it, and the dwell ends when the outsiders exceed 2 plus a tenth of the
  // samples seen (so an odd noisy pose does not split a dwell, and a slow drift still ends one).
  const std::size_t n = tip.size();
  std::vector<Dwell> out;
  std::size_t i = 0;
  while (i < n) {
    Eigen::Vector3d mean = tip[i];
    std::size_t count = 1, outside = 0, last_in = i;
    for (std::size_t j = i + 1; j < n; ++j) {
      if ((tip[j] - mean).norm() <= options.radius_mm) {
        mean = (mean * static_cast<double>(count) + tip[j]) / static_cast<double>(count + 1);
        ++count;
        last_in = j;
      } else if (++outside > 2 + (j - i + 1) / 10) {
        break;
      }
    }
    if (t[last_in] - t[i] < options.min_duration_s) {
      ++i;
      continue;
    }
    Dwell d;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = i; k <= last_in; ++k) {
      if ((tip[k] - mean).norm() <= options.radius_mm) {
        sum += tip[k];
        ++d.samples;
      }
    }
    d.mean_mm = sum / static_cast<double>(d.samples);
    d.start_s = t[i];
    d.end_s = t[last_in];
    double sq = 0;
    for (std::size_t k = i; k <= last_in; ++k) {
      if ((tip[k] - mean).norm() <= options.radius_mm) sq += (tip[k] - d.mean_mm).squaredNorm();
    }
    d.rms_spread_mm = std::sqrt(sq / static_cast<double>(d.samples));
    out.push_back(d);
    i = last_in + 1;
  }
  return out;
}

}  // namespace ignav::registration
