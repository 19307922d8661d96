// SPDX-License-Identifier: BSD-3-Clause
// `ignav bench goicp`: Go-ICP from random poses against plain ICP, success rates and times, on a
// model's traced patch (or on a data cloud registered as it lies, as Go-ICP's own demo does).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/registration/go_icp.hpp"

namespace ignav::experiments {

struct GoIcpBench {
  std::filesystem::path model;
  std::filesystem::path data;  ///< a data cloud registered as it lies (Go-ICP's demo), instead of patches of the model
  std::filesystem::path truth; ///< with --data: T_model_data, for the error of the answer
  std::size_t model_points = 175000;
  std::size_t points = 300;
  int trials = 20;
  double noise_mm = 0.3;
  double success_mm = 2.0;
  double time_limit_s = 30;
  double tolerance_mm2 = registration::GoIcpOptions{}.tolerance_mm2;
  double outlier_fraction = registration::GoIcpOptions{}.outlier_fraction;
  double basin_mm = registration::GoIcpOptions{}.basin_mm;
  std::size_t search_points = registration::GoIcpOptions{}.search_points;
  int threads = 1;
  std::uint32_t seed = 1;
  /// Each trial as it ends (its row of per_trial), for a progress line; may be empty.
  std::function<void(int trial, const nlohmann::json& row)> on_trial;
};

/// The report: model and patch sizes, per-trial rows, Go-ICP's success, optimality and times, and
/// plain ICP's. invalid_argument for too few trials, points or threads; io errors name the file.
[[nodiscard]] Result<nlohmann::json> run_goicp_bench(const GoIcpBench& options);

}  // namespace ignav::experiments
