// SPDX-License-Identifier: BSD-3-Clause
// Order statistics of measured values (times, errors), as every report states them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace ignav {

/// The q-quantile (0..1) of the values by the nearest rank; 0 for none.
[[nodiscard]] inline double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(std::lround(std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1)))];
}

}  // namespace ignav
