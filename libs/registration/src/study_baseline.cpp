// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/study_baseline.hpp"

#include <algorithm>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "ignav/registration/paired_point.hpp"

namespace ignav::registration {

namespace {

double extent_of(std::span<const Eigen::Vector3d> p, std::span<const std::size_t> use) {
  double out = 0;
  for (const auto a : use)
    for (const auto b : use) out = std::max(out, (p[a] - p[b]).norm());
  return out;
}

/// The order of the points along their principal axis (sign as the eigen solver gives it).
std::vector<std::size_t> principal_order(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& x : p) C += (x - mean) * (x - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  const Eigen::Vector3d axis = eig.eigenvectors().col(2);
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return (p[a] - mean).dot(axis) < (p[b] - mean).dot(axis); });
  return order;
}

}  // namespace

std::vector<std::size_t> drop_outliers_by_extent(std::span<const Eigen::Vector3d> c, double model_extent_mm, double tolerance_mm) {
  std::vector<std::size_t> kept(c.size());
  std::iota(kept.begin(), kept.end(), 0);
  while (kept.size() > 2 && extent_of(c, kept) > model_extent_mm + tolerance_mm) {
    std::size_t worst = 0;
    double worst_mean = -1;
    for (std::size_t i = 0; i < kept.size(); ++i) {
      double sum = 0;
      for (const auto j : kept) sum += (c[kept[i]] - c[j]).norm();
      const double mean = sum / static_cast<double>(kept.size() - 1);
      if (mean > worst_mean) {
        worst_mean = mean;
        worst = i;
      }
    }
    kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  return kept;
}

Result<BaselineMatch> principal_axis_match(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model, double tolerance_mm) {
  if (model.size() < 3) return fail(Errc::ill_conditioned, fmt::format("the model has {} points; at least 3 are needed", model.size()));
  std::vector<std::size_t> all_model(model.size());
  std::iota(all_model.begin(), all_model.end(), 0);
  const auto kept = drop_outliers_by_extent(candidates, extent_of(model, all_model), tolerance_mm);
  if (kept.size() < 3) return fail(Errc::ill_conditioned, fmt::format("{} candidates are left after the outlier rule; at least 3 are needed", kept.size()));
  std::vector<Eigen::Vector3d> found, drawn(model.begin(), model.end());
  for (const auto k : kept) found.push_back(candidates[k]);
  const auto found_order = principal_order(found);
  const auto model_order = principal_order(drawn);
  const std::size_t n = std::min(found_order.size(), model_order.size());
  std::optional<BaselineMatch> best;
  for (const bool reversed : {false, true}) {
    std::vector<Eigen::Vector3d> f, m;
    BaselineMatch out;
    out.kept = kept.size();
    out.correspondence.assign(model.size(), -1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t fi = found_order[reversed ? found_order.size() - 1 - i : i];
      f.push_back(found[fi]);
      m.push_back(drawn[model_order[i]]);
      out.correspondence[model_order[i]] = static_cast<int>(kept[fi]);
    }
    out.T_candidates_model = fit_rigid(f, m);
    double sum = 0;
    for (std::size_t i = 0; i < f.size(); ++i) sum += (out.T_candidates_model * m[i] - f[i]).squaredNorm();
    out.rms_mm = std::sqrt(sum / static_cast<double>(f.size()));
    if (!best || out.rms_mm < best->rms_mm) best = std::move(out);
  }
  return *best;
}

}  // namespace ignav::registration
