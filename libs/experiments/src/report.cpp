// SPDX-License-Identifier: BSD-3-Clause
#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ignav/core/rigid.hpp"

namespace ignav::experiments::detail {

nlohmann::json summary_of(const std::vector<double>& v) {
  if (v.empty()) return nlohmann::json{{"mean", nullptr}, {"max", nullptr}};
  double mean = 0, mx = v.front();
  for (const double x : v) {
    mean += x;
    mx = std::max(mx, x);
  }
  mean /= static_cast<double>(v.size());
  double var = 0;
  for (const double x : v) var += (x - mean) * (x - mean);
  return {{"mean", mean}, {"sd", v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0}, {"max", mx}};
}

Eigen::Vector3d random_direction(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d d(n(rng), n(rng), n(rng));
  return d.normalized();
}

Rigid3 perturbed(const Rigid3& T, const Eigen::Vector3d& centre, double mm, double degrees, std::mt19937& rng) {
  Rigid3 d = Rigid3::Identity();
  d.linear() = so3_exp(random_direction(rng) * degrees * std::numbers::pi / 180);
  d.translation() = centre + random_direction(rng) * mm - d.linear() * centre;
  return T * d;
}

}  // namespace ignav::experiments::detail
