// SPDX-License-Identifier: BSD-3-Clause
// CMA-ES on the standard test functions, from a far start and with scales that differ by orders
// of magnitude, and bad input.
#include "ignav/xray/cmaes.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace ignav::xray {
namespace {

TEST(Cmaes, FindsTheMinimumOfASphereAnEllipsoidAndRosenbrocksValley) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    CmaesOptions o;
    o.seed = seed;
    o.tolerance_x = 1e-8;
    o.tolerance_f = 0;  // run to tolerance_x
    o.max_evaluations = 20000;
    auto sphere = minimise_cmaes([](const Eigen::VectorXd& x) { return (x.array() - 3).square().sum(); }, Eigen::VectorXd::Zero(6),
                                 Eigen::VectorXd::Ones(6), o);
    ASSERT_TRUE(sphere);
    EXPECT_LT((sphere->x.array() - 3).abs().maxCoeff(), 1e-5) << "seed " << seed;
    // An ill-conditioned, rotated ellipsoid (condition 1e6).
    const auto ellipsoid = [](const Eigen::VectorXd& x) {
      double s = 0;
      for (int i = 0; i < 6; ++i) {
        const double r = (i + 1 < 6 ? x(i) + x(i + 1) : x(i) - x(0)) / std::sqrt(2.0);
        s += std::pow(1e6, i / 5.0) * r * r;
      }
      return s;
    };
    auto e = minimise_cmaes(ellipsoid, Eigen::VectorXd::Constant(6, 2.0), Eigen::VectorXd::Ones(6), o);
    ASSERT_TRUE(e);
    EXPECT_LT(e->f, 1e-8) << "seed " << seed;
    auto rosen = minimise_cmaes(
        [](const Eigen::VectorXd& x) {
          double s = 0;
          for (int i = 0; i + 1 < x.size(); ++i) s += 100 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1 - x(i), 2);
          return s;
        },
        Eigen::VectorXd::Constant(4, -1.0), Eigen::VectorXd::Ones(4), o);
    ASSERT_TRUE(rosen);
    EXPECT_LT((rosen->x.array() - 1).abs().maxCoeff(), 1e-3) << "seed " << seed << ": " << rosen->x.transpose();
  }
}

TEST(Cmaes, ScalesLetParametersOfDifferentUnitsStartEquallySpread) {
  // A minimum at (0.002 rad, 40 mm): hopeless with one step for both, found with scales 0.01 and 10.
  Eigen::VectorXd scale(2);
  scale << 0.01, 10.0;
  auto r = minimise_cmaes([](const Eigen::VectorXd& x) { return std::pow((x(0) - 0.002) / 0.01, 2) + std::pow((x(1) - 40) / 10, 2); },
                          Eigen::VectorXd::Zero(2), scale);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->x(0), 0.002, 1e-5);
  EXPECT_NEAR(r->x(1), 40, 1e-2);
  EXPECT_FALSE(r->stopped.empty());
}

TEST(Cmaes, NanCandidatesLoseAndBadInputIsNamed) {
  auto r = minimise_cmaes([](const Eigen::VectorXd& x) { return x(0) < 0 ? std::nan("") : (x(0) - 1) * (x(0) - 1); }, Eigen::VectorXd::Constant(1, 2.0),
                          Eigen::VectorXd::Ones(1));
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->x(0), 1, 1e-3);
  EXPECT_FALSE(minimise_cmaes([](const Eigen::VectorXd&) { return 0.0; }, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(3)));
  EXPECT_FALSE(minimise_cmaes([](const Eigen::VectorXd&) { return 0.0; }, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2)));
  EXPECT_FALSE(minimise_cmaes([](const Eigen::VectorXd&) { return 0.0; }, Eigen::VectorXd(), Eigen::VectorXd()));
  const auto capped = minimise_cmaes([](const Eigen::VectorXd& x) { return x.squaredNorm(); }, Eigen::VectorXd::Constant(3, 5.0),
                                     Eigen::VectorXd::Ones(3), {.population = 0, .sigma = 1, .max_evaluations = 50, .tolerance_x = 1e-12, .tolerance_f = 0, .seed = 1});
  ASSERT_TRUE(capped);
  EXPECT_EQ(capped->stopped, "max_evaluations");
  EXPECT_LE(capped->evaluations, 50);
}

}  // namespace
}  // namespace ignav::xray
