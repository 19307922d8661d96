// SPDX-License-Identifier: BSD-3-Clause
// What the evaluations share: a list's mean, sd and max as a report states them, and random
// directions and pose offsets for their starts.
#pragma once

#include <random>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"

namespace ignav::experiments::detail {

/// {mean, sd (sample), max}; mean and max null for an empty list.
[[nodiscard]] nlohmann::json summary_of(const std::vector<double>& values);

/// A uniformly random unit vector.
[[nodiscard]] Eigen::Vector3d random_direction(std::mt19937& rng);

/// T moved by mm and turned by degrees about `centre` (in T's own frame), each in a random
/// direction (the rotation's drawn first): T * d.
[[nodiscard]] Rigid3 perturbed(const Rigid3& T, const Eigen::Vector3d& centre, double mm, double degrees, std::mt19937& rng);

}  // namespace ignav::experiments::detail
