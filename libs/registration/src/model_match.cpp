// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/model_match.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "ignav/registration/paired_point.hpp"
#include "ignav/registration/robust_paired.hpp"

namespace ignav::registration {
namespace {

struct Candidate {
  Rigid3 T = Rigid3::Identity();
  std::vector<int> correspondence;
  Labelling labelling;
};

/// Each model point takes the nearest candidate within the tolerance of where T puts it (nearest
/// pairs first, one candidate per model point); refitted on those, twice.
Candidate assign(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model, Rigid3 T, double tolerance) {
  Candidate out;
  for (int round = 0; round < 3; ++round) {
    std::vector<std::tuple<double, std::size_t, std::size_t>> near;  // distance, model point, candidate
    for (std::size_t j = 0; j < model.size(); ++j) {
      const Eigen::Vector3d p = T * model[j];
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        const double d = (candidates[i] - p).norm();
        if (d <= tolerance) near.emplace_back(d, j, i);
      }
    }
    std::sort(near.begin(), near.end());
    std::vector<int> correspondence(model.size(), -1);
    std::vector<char> taken(candidates.size(), 0);
    std::vector<Eigen::Vector3d> fixed, moving;
    for (const auto& [d, j, i] : near) {
      if (correspondence[j] >= 0 || taken[i]) continue;
      correspondence[j] = static_cast<int>(i);
      taken[i] = 1;
    }
    for (std::size_t j = 0; j < model.size(); ++j) {
      if (correspondence[j] < 0) continue;
      fixed.push_back(candidates[static_cast<std::size_t>(correspondence[j])]);
      moving.push_back(model[j]);
    }
    out.T = T;
    out.correspondence = correspondence;
    if (fixed.size() < 3 || round == 2) break;
    T = fit_rigid(fixed, moving);
  }
  double sq = 0;
  std::size_t matched = 0;
  for (std::size_t j = 0; j < model.size(); ++j) {
    if (out.correspondence[j] < 0) continue;
    sq += (candidates[static_cast<std::size_t>(out.correspondence[j])] - out.T * model[j]).squaredNorm();
    ++matched;
  }
  out.labelling.matched = matched;
  out.labelling.rms_mm = matched ? std::sqrt(sq / static_cast<double>(matched)) : 0.0;
  out.labelling.score_mm2 = (sq + tolerance * tolerance * static_cast<double>(model.size() - matched)) / static_cast<double>(model.size());
  return out;
}

/// The labelling of the largest consistent set among the allowed pairs (candidate, model point).
std::optional<Candidate> labelling_among(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model,
                                         const std::vector<std::pair<std::size_t, std::size_t>>& pairs, double tolerance) {
  if (pairs.size() < 3) return std::nullopt;
  std::vector<Eigen::Vector3d> fixed, moving;
  for (const auto& [i, j] : pairs) {
    fixed.push_back(candidates[i]);
    moving.push_back(model[j]);
  }
  const auto robust = register_paired_points_robust(fixed, moving, {.noise_bound_mm = tolerance, .estimate_scale = false});
  if (!robust) return std::nullopt;
  return assign(candidates, model, robust->T_fixed_moving, tolerance);
}

}  // namespace

Result<ModelMatch> match_model(std::span<const Eigen::Vector3d> candidates, std::span<const Eigen::Vector3d> model, const ModelMatchOptions& o) {
  if (model.size() < 3) return fail(Errc::invalid_argument, fmt::format("the model has {} points; matching needs at least 3", model.size()));
  if (!(o.tolerance_mm > 0) || !std::isfinite(o.tolerance_mm))
    return fail(Errc::invalid_argument, fmt::format("the tolerance {} mm must be positive", o.tolerance_mm));
  for (std::size_t j = 0; j < model.size(); ++j)
    if (!model[j].allFinite()) return fail(Errc::invalid_argument, fmt::format("model point {} is not finite", j));
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (!candidates[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("candidate {} is not finite", i));
  // A collinear model leaves a rotation about its line free: no match can say where the holder is.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : model) mean += p / static_cast<double>(model.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : model) cov += (p - mean) * (p - mean).transpose() / static_cast<double>(model.size());
  const Eigen::Vector3d moments = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();  // ascending
  if (!(moments(1) > 1e-6 * std::max(1.0, moments(2))))
    return fail(Errc::ill_conditioned, fmt::format("the model's {} points are (nearly) collinear (second principal moment {:.3g} mm^2): "
                                                   "a rotation about their line is not determined",
                                                   model.size(), moments(1)));
  const std::size_t need = std::max<std::size_t>(3, o.min_matched);
  if (candidates.size() < need)
    return fail(Errc::ill_conditioned, fmt::format("{} candidates found; the match needs at least {} of the model's {} points", candidates.size(),
                                                   need, model.size()));

  std::vector<std::pair<std::size_t, std::size_t>> all;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    for (std::size_t j = 0; j < model.size(); ++j) all.emplace_back(i, j);
  auto first = labelling_among(candidates, model, all, o.tolerance_mm);
  if (!first) return fail(Errc::ill_conditioned, "no 3 candidates keep the model's distances to each other within the tolerance");
  // The rival: the largest consistent set among the pairs the first labelling did not use.
  std::set<std::pair<std::size_t, std::size_t>> used;
  for (std::size_t j = 0; j < model.size(); ++j)
    if (first->correspondence[j] >= 0) used.emplace(static_cast<std::size_t>(first->correspondence[j]), j);
  std::vector<std::pair<std::size_t, std::size_t>> rest;
  for (const auto& p : all)
    if (!used.contains(p)) rest.push_back(p);
  auto second = labelling_among(candidates, model, rest, o.tolerance_mm);
  if (second && second->labelling.score_mm2 < first->labelling.score_mm2) std::swap(first, second);

  ModelMatch out;
  out.T_candidates_model = first->T;
  out.correspondence = first->correspondence;
  out.matched = first->labelling.matched;
  out.rms_mm = first->labelling.rms_mm;
  out.score_mm2 = first->labelling.score_mm2;
  if (second) out.second_best = second->labelling;
  std::vector<char> taken(candidates.size(), 0);
  for (std::size_t j = 0; j < model.size(); ++j) {
    if (out.correspondence[j] < 0) out.unmatched_model.push_back(j);
    else taken[static_cast<std::size_t>(out.correspondence[j])] = 1;
  }
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (!taken[i]) out.unmatched_candidates.push_back(i);
  if (out.matched < need)
    return fail(Errc::ill_conditioned, fmt::format("only {} of the model's {} points were found among {} candidates (at least {} needed)", out.matched,
                                                   model.size(), candidates.size(), need));
  // Ambiguous: the rival explains about as many points (one fewer at most) about as closely (within
  // twice the RMS, or within half the tolerance when both are that close).
  out.ambiguous = second && second->labelling.matched >= 3 && second->labelling.matched + 1 >= out.matched &&
                  second->labelling.rms_mm <= std::max(2.0 * out.rms_mm, 0.5 * o.tolerance_mm);
  if (out.ambiguous)
    out.warnings.push_back(fmt::format("another labelling fits almost as well ({} points at {:.3f} mm RMS against {} at {:.3f} mm): the model may "
                                       "have a symmetry; the pose is not certain",
                                       second->labelling.matched, second->labelling.rms_mm, out.matched, out.rms_mm));
  if (!out.unmatched_model.empty())
    out.warnings.push_back(fmt::format("{} of the model's {} points were not found", out.unmatched_model.size(), model.size()));
  return out;
}

}  // namespace ignav::registration
