// SPDX-License-Identifier: BSD-3-Clause
// `ignav register`: registration from files, with its error analysis, as a report (JSON).
//   points   paired points (fixed and moving point files, or a pointer recording whose holds are
//            the digitized fiducials), FRE, leave-one-out, the FLE estimate, TRE predicted at targets
//   surface  traced points to a model (mesh or point cloud): the coverage gate, then ICP from an
//            initial pose or Go-ICP with no initial pose
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/registration/dwell.hpp"

namespace ignav::tasks {

struct RegisterPointsOptions {
  std::filesystem::path fixed;
  std::filesystem::path moving;
  std::filesystem::path recording;
  std::string transform;
  std::filesystem::path tip;
  std::filesystem::path targets;
  double fle_mm = 0;  // 0: use the estimate from FRE
  registration::HoldOptions dwell;  ///< its hold is dwell_s
  double dwell_s = 1.0;
  std::filesystem::path out;
};
[[nodiscard]] Result<nlohmann::json> register_points(const RegisterPointsOptions& options);

struct RegisterSurfaceOptions {
  std::filesystem::path model;
  std::filesystem::path points;
  std::string method = "icp";
  std::string metric = "plane";
  std::filesystem::path initial;
  double downsample_mm = 2.0;
  double trim = 1.0;
  double max_distance_mm = 1e9;
  int iterations = 100;
  double min_coverage = 0.28;
  double time_limit_s = 30;
  std::filesystem::path out;
  std::function<void(double)> progress;  ///< Go-ICP: the fraction of rotations settled
};
/// ill_conditioned when the tracing covers less than min_coverage of the model's surface.
[[nodiscard]] Result<nlohmann::json> register_surface(const RegisterSurfaceOptions& options);

}  // namespace ignav::tasks
