// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/robust_paired.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace ignav::registration {
namespace {

struct Similarity {
  double s = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();  ///< of the fixed points, largest first
};

/// Least squares f = s R m + t over the chosen pairs (Umeyama 1991), s fixed at 1 unless asked.
Similarity fit(std::span<const Eigen::Vector3d> f, std::span<const Eigen::Vector3d> m, const std::vector<std::size_t>& idx, bool scale) {
  Eigen::Vector3d cf = Eigen::Vector3d::Zero(), cm = Eigen::Vector3d::Zero();
  for (auto i : idx) {
    cf += f[i];
    cm += m[i];
  }
  cf /= static_cast<double>(idx.size());
  cm /= static_cast<double>(idx.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero(), Sf = Eigen::Matrix3d::Zero();
  double var_m = 0;
  for (auto i : idx) {
    H += (m[i] - cm) * (f[i] - cf).transpose();
    Sf += (f[i] - cf) * (f[i] - cf).transpose();
    var_m += (m[i] - cm).squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1, 1, (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0);
  Similarity out;
  out.R = svd.matrixV() * d.asDiagonal() * svd.matrixU().transpose();
  if (scale && var_m > 0) out.s = svd.singularValues().dot(d) / var_m;
  out.t = cf - out.s * out.R * cm;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Sf / static_cast<double>(idx.size()));
  out.moments = eig.eigenvalues().reverse();
  return out;
}

/// Candidate scales: each pair of pairs allows |d_f - s d_m| <= 2 bound, an interval of s. The
/// deepest overlaps of those intervals (their midpoints), deepest first. Short pairs allow wide
/// intervals that pile up anywhere, so the deepest alone can be wrong when most pairs are outliers;
/// the caller keeps the candidate whose consistency graph has the largest clique.
std::vector<double> scale_candidates(std::span<const Eigen::Vector3d> f, std::span<const Eigen::Vector3d> m, double bound,
                                     std::size_t count) {
  std::vector<std::pair<double, int>> events;
  for (std::size_t i = 0; i < f.size(); ++i) {
    for (std::size_t j = i + 1; j < f.size(); ++j) {
      const double dm = (m[i] - m[j]).norm(), df = (f[i] - f[j]).norm();
      if (dm <= 2 * bound) continue;  // too short to say anything about scale
      events.emplace_back(std::max(0.0, (df - 2 * bound) / dm), +1);
      events.emplace_back((df + 2 * bound) / dm, -1);
    }
  }
  std::sort(events.begin(), events.end(), [](const auto& a, const auto& b) { return a.first < b.first || (a.first == b.first && a.second > b.second); });
  std::vector<std::pair<int, double>> peaks;  // (depth, scale) where the depth stops rising
  int depth = 0;
  for (std::size_t k = 0; k < events.size(); ++k) {
    depth += events[k].second;
    if (events[k].second > 0 && k + 1 < events.size() && events[k + 1].second < 0) {
      peaks.emplace_back(depth, 0.5 * (events[k].first + events[k + 1].first));
    }
  }
  std::stable_sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> out;
  for (std::size_t k = 0; k < peaks.size() && out.size() < count; ++k) out.push_back(peaks[k].second);
  if (out.empty()) out.push_back(1.0);
  return out;
}

/// Maximum clique by branch and bound with greedy-colouring bounds (Tomita and Seki's MCQ).
class MaxClique {
 public:
  explicit MaxClique(std::vector<std::vector<char>> adjacency) : adj_(std::move(adjacency)) {}

  std::vector<std::size_t> solve() {
    std::vector<std::size_t> order(adj_.size());
    std::iota(order.begin(), order.end(), 0);
    // Highest degree first makes the colouring bound tight early.
    std::vector<std::size_t> degree(adj_.size(), 0);
    for (std::size_t i = 0; i < adj_.size(); ++i) degree[i] = static_cast<std::size_t>(std::count(adj_[i].begin(), adj_[i].end(), 1));
    std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return degree[a] > degree[b]; });
    std::vector<std::size_t> current;
    expand(current, order);
    std::sort(best_.begin(), best_.end());
    return best_;
  }

 private:
  void expand(std::vector<std::size_t>& current, const std::vector<std::size_t>& candidates) {
    // Colour the candidates greedily; vertex k with colour c can extend `current` by at most c.
    std::vector<std::size_t> sorted;
    std::vector<int> bound;
    colour(candidates, sorted, bound);
    for (std::size_t k = sorted.size(); k-- > 0;) {
      if (current.size() + static_cast<std::size_t>(bound[k]) <= best_.size()) return;
      const std::size_t v = sorted[k];
      current.push_back(v);
      std::vector<std::size_t> next;
      for (std::size_t q = 0; q < k; ++q) {
        if (adj_[v][sorted[q]]) next.push_back(sorted[q]);
      }
      if (next.empty()) {
        if (current.size() > best_.size()) best_ = current;
      } else {
        expand(current, next);
      }
      current.pop_back();
    }
  }

  void colour(const std::vector<std::size_t>& candidates, std::vector<std::size_t>& sorted, std::vector<int>& bound) const {
    std::vector<std::vector<std::size_t>> classes;
    for (std::size_t v : candidates) {
      std::size_t c = 0;
      for (; c < classes.size(); ++c) {
        if (std::none_of(classes[c].begin(), classes[c].end(), [&](std::size_t u) { return adj_[v][u] != 0; })) break;
      }
      if (c == classes.size()) classes.emplace_back();
      classes[c].push_back(v);
    }
    for (std::size_t c = 0; c < classes.size(); ++c) {
      for (std::size_t v : classes[c]) {
        sorted.push_back(v);
        bound.push_back(static_cast<int>(c + 1));
      }
    }
  }

  std::vector<std::vector<char>> adj_;
  std::vector<std::size_t> best_;
};

}  // namespace

Result<RobustPairedRegistration> register_paired_points_robust(std::span<const Eigen::Vector3d> fixed,
                                                               std::span<const Eigen::Vector3d> moving,
                                                               const RobustPairedOptions& options) {
  if (fixed.size() != moving.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} fixed points but {} moving points; they must pair up", fixed.size(), moving.size()));
  }
  if (fixed.size() < 3) return fail(Errc::invalid_argument, fmt::format("registration needs at least 3 pairs, got {}", fixed.size()));
  if (!(options.noise_bound_mm > 0) || !std::isfinite(options.noise_bound_mm)) {
    return fail(Errc::invalid_argument, fmt::format("noise bound {} mm: expected a positive, finite value", options.noise_bound_mm));
  }
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    if (!fixed[i].allFinite() || !moving[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("pair {} is not finite", i));
  }
  const double b = options.noise_bound_mm;
  const std::size_t n = fixed.size();
  RobustPairedRegistration out;
  const auto clique_at = [&](double scale) {
    std::vector<std::vector<char>> adj(n, std::vector<char>(n, 0));
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const double gap = std::abs((fixed[i] - fixed[j]).norm() - scale * (moving[i] - moving[j]).norm());
        adj[i][j] = adj[j][i] = gap <= 2 * b ? 1 : 0;
      }
    }
    return MaxClique(std::move(adj)).solve();
  };
  std::vector<std::size_t> set;
  for (double scale : options.estimate_scale ? scale_candidates(fixed, moving, b, 8) : std::vector<double>{1.0}) {
    auto clique = clique_at(scale);
    if (clique.size() > set.size()) set = std::move(clique);
  }
  out.clique_size = set.size();
  if (set.size() < 3) {
    return fail(Errc::ill_conditioned, fmt::format("no 3 of the {} pairs keep their distances to each other within 2 x {} mm; "
                                                   "the bound is too tight or the correspondences are all wrong",
                                                   n, b));
  }
  Similarity S = fit(fixed, moving, set, options.estimate_scale);
  for (int round = 0; round < 2; ++round) {
    std::vector<std::size_t> inliers;
    for (std::size_t i = 0; i < n; ++i) {
      if ((S.s * S.R * moving[i] + S.t - fixed[i]).norm() <= 3 * b) inliers.push_back(i);
    }
    if (inliers.size() < 3) break;
    set = std::move(inliers);
    S = fit(fixed, moving, set, options.estimate_scale);
  }
  if (!(S.moments(1) > b * b * 1e-4)) {
    return fail(Errc::ill_conditioned, fmt::format("the {} consistent pairs are (nearly) collinear (second principal moment {:.3g} mm^2); "
                                                   "a rotation about their line is not determined",
                                                   set.size(), S.moments(1)));
  }
  double sq = 0;
  for (auto i : set) sq += (S.s * S.R * moving[i] + S.t - fixed[i]).squaredNorm();
  out.scale = S.s;
  out.T_fixed_moving.linear() = S.R;
  out.T_fixed_moving.translation() = S.t;
  out.inliers = std::move(set);
  out.inlier_rms_mm = std::sqrt(sq / static_cast<double>(out.inliers.size()));
  return out;
}

}  // namespace ignav::registration
