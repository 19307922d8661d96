// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/cmaes.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

namespace ignav::xray {

Result<CmaesResult> minimise_cmaes(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& start, const Eigen::VectorXd& scale,
                                   const CmaesOptions& o) {
  const int n = static_cast<int>(start.size());
  if (n == 0) return fail(Errc::invalid_argument, "CMA-ES needs at least one parameter");
  if (scale.size() != start.size()) return fail(Errc::invalid_argument, fmt::format("{} parameters but {} scales", n, scale.size()));
  if (!start.allFinite() || !(scale.array() > 0).all() || !scale.allFinite())
    return fail(Errc::invalid_argument, "the start must be finite and every scale positive");
  if (!(o.sigma > 0) || o.max_evaluations < 1 || o.population < 0 || !(o.tolerance_x > 0))
    return fail(Errc::invalid_argument, "sigma and tolerance_x must be positive, max_evaluations at least 1, the population not negative");
  const int lambda = o.population > 0 ? std::max(2, o.population) : 4 + static_cast<int>(std::floor(3 * std::log(n)));
  const int mu = lambda / 2;
  Eigen::VectorXd w(mu);
  for (int i = 0; i < mu; ++i) w(i) = std::log(mu + 0.5) - std::log(i + 1.0);
  w /= w.sum();
  const double mu_eff = 1.0 / w.squaredNorm();
  const double dn = n;
  const double c_sigma = (mu_eff + 2) / (dn + mu_eff + 5);
  const double d_sigma = 1 + 2 * std::max(0.0, std::sqrt((mu_eff - 1) / (dn + 1)) - 1) + c_sigma;
  const double c_c = (4 + mu_eff / dn) / (dn + 4 + 2 * mu_eff / dn);
  const double c_1 = 2 / ((dn + 1.3) * (dn + 1.3) + mu_eff);
  const double c_mu = std::min(1 - c_1, 2 * (mu_eff - 2 + 1 / mu_eff) / ((dn + 2) * (dn + 2) + mu_eff));
  const double chi_n = std::sqrt(dn) * (1 - 1 / (4 * dn) + 1 / (21 * dn * dn));

  // In units of scale around start: x = start + scale .* u.
  const auto to_x = [&](const Eigen::VectorXd& u) -> Eigen::VectorXd { return start + scale.cwiseProduct(u); };
  const auto value = [&](const Eigen::VectorXd& u) {
    const double v = f(to_x(u));
    return std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
  };
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss;
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n), p_sigma = Eigen::VectorXd::Zero(n), p_c = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd C = Eigen::MatrixXd::Identity(n, n), B = C;
  Eigen::VectorXd D = Eigen::VectorXd::Ones(n);
  double sigma = o.sigma;
  CmaesResult out;
  out.x = start;
  out.f = value(m);
  out.evaluations = 1;
  std::deque<double> recent;
  std::vector<Eigen::VectorXd> ys(static_cast<std::size_t>(lambda)), us(static_cast<std::size_t>(lambda));
  std::vector<double> fs(static_cast<std::size_t>(lambda));
  std::vector<int> order(static_cast<std::size_t>(lambda));
  while (true) {
    for (int k = 0; k < lambda; ++k) {
      Eigen::VectorXd z(n);
      for (int i = 0; i < n; ++i) z(i) = gauss(rng);
      ys[static_cast<std::size_t>(k)] = B * D.cwiseProduct(z);
      us[static_cast<std::size_t>(k)] = m + sigma * ys[static_cast<std::size_t>(k)];
      fs[static_cast<std::size_t>(k)] = value(us[static_cast<std::size_t>(k)]);
      ++out.evaluations;
      if (fs[static_cast<std::size_t>(k)] < out.f) {
        out.f = fs[static_cast<std::size_t>(k)];
        out.x = to_x(us[static_cast<std::size_t>(k)]);
      }
    }
    ++out.generations;
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return fs[static_cast<std::size_t>(a)] < fs[static_cast<std::size_t>(b)]; });
    Eigen::VectorXd y_w = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < mu; ++i) y_w += w(i) * ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
    m += sigma * y_w;
    // C^-1/2 y_w = B D^-1 B^T y_w
    const Eigen::VectorXd c_inv_half_y = B * (B.transpose() * y_w).cwiseQuotient(D);
    p_sigma = (1 - c_sigma) * p_sigma + std::sqrt(c_sigma * (2 - c_sigma) * mu_eff) * c_inv_half_y;
    const double ps_norm = p_sigma.norm();
    const bool h_sigma = ps_norm / std::sqrt(1 - std::pow(1 - c_sigma, 2.0 * out.generations)) < (1.4 + 2 / (dn + 1)) * chi_n;
    p_c = (1 - c_c) * p_c + (h_sigma ? std::sqrt(c_c * (2 - c_c) * mu_eff) : 0.0) * y_w;
    Eigen::MatrixXd rank_mu = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < mu; ++i) {
      const auto& y = ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      rank_mu += w(i) * y * y.transpose();
    }
    C = (1 - c_1 - c_mu) * C + c_1 * (p_c * p_c.transpose() + (h_sigma ? 0.0 : c_c * (2 - c_c)) * C) + c_mu * rank_mu;
    sigma *= std::exp((c_sigma / d_sigma) * (ps_norm / chi_n - 1));
    C = 0.5 * (C + C.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(C);
    B = eig.eigenvectors();
    D = eig.eigenvalues().cwiseMax(1e-20).cwiseSqrt();

    recent.push_back(fs[static_cast<std::size_t>(order.front())]);
    if (recent.size() > 10) recent.pop_front();
    if (sigma * D.maxCoeff() < o.tolerance_x) {
      out.stopped = "tolerance_x";
      break;
    }
    if (recent.size() == 10 && *std::max_element(recent.begin(), recent.end()) - *std::min_element(recent.begin(), recent.end()) < o.tolerance_f) {
      out.stopped = "tolerance_f";
      break;
    }
    if (out.evaluations + lambda > o.max_evaluations) {
      out.stopped = "max_evaluations";
      break;
    }
  }
  return out;
}

}  // namespace ignav::xray
