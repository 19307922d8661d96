// SPDX-License-Identifier: BSD-3-Clause
// Paired-point registration against known transforms, with seeded FLE, and the error predictions
// against Monte Carlo.
#include "ignav/registration/paired_point.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::registration {
namespace {

Rigid3 known() {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0.4, -1.1, 2.3));
  T.translation() = Eigen::Vector3d(-120, 35, 410);
  return T;
}

/// Six fiducials spread over a head-sized volume (mm).
std::vector<Eigen::Vector3d> fiducials() {
  return {{-60, -40, 10}, {55, -35, 0}, {0, 70, 20}, {-40, 30, 60}, {45, 40, 55}, {5, -5, 90}};
}

TEST(PairedPoint, RecoversAnExactTransform) {
  const auto fixed = fiducials();
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : fixed) moving.push_back(known().inverse() * p);
  const auto r = register_paired_points(fixed, moving);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LT((r->T_fixed_moving.matrix() - known().matrix()).norm(), 1e-9);
  EXPECT_LT(r->fre_mm, 1e-9);
  ASSERT_EQ(r->leave_one_out_mm.size(), fixed.size());
  for (double e : r->leave_one_out_mm) EXPECT_LT(e, 1e-9);
  EXPECT_TRUE(r->warnings.empty());
}

TEST(PairedPoint, NeverReturnsAReflection) {
  // The moving points are the mirror image of the fixed ones: the least-squares orthogonal matrix
  // is a reflection (determinant -1); the registration must return the best rotation instead.
  const auto fixed = fiducials();
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : fixed) moving.emplace_back(-p.x(), p.y(), p.z());
  const auto r = register_paired_points(fixed, moving);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->T_fixed_moving.linear().determinant(), 1.0, 1e-12);
  EXPECT_GT(r->fre_mm, 1.0);  // a mirror image cannot be matched by a rotation
}

TEST(PairedPoint, FleAndTrePredictionsAgreeWithMonteCarlo) {
  // Isotropic FLE of 1 mm RMS (0.577 mm per axis), 2000 trials: the FRE-based FLE estimate and the
  // predicted TRE at two targets must match what the trials show within 8 % (sized from this sweep).
  const auto fixed = fiducials();
  const double fle_rms = 1.0, sigma = fle_rms / std::sqrt(3.0);
  const std::vector<Eigen::Vector3d> targets{{0, 0, 40}, {0, 0, 150}};
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, sigma);
  double fle_sq = 0, fre_sq = 0;
  std::vector<double> tre_sq(targets.size(), 0.0);
  const int trials = 2000;
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector3d> moving;
    for (const auto& p : fixed) moving.push_back(known().inverse() * (p + Eigen::Vector3d(g(rng), g(rng), g(rng))));
    const auto r = register_paired_points(fixed, moving);
    ASSERT_TRUE(r);
    fle_sq += r->fle_estimate_mm * r->fle_estimate_mm;
    fre_sq += r->fre_mm * r->fre_mm;
    for (std::size_t t = 0; t < targets.size(); ++t) tre_sq[t] += (r->T_fixed_moving * (known().inverse() * targets[t]) - targets[t]).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(fle_sq / trials), fle_rms, 0.08 * fle_rms);
  const auto predicted = predict_tre_mm(fixed, targets, fle_rms);
  ASSERT_TRUE(predicted);
  for (std::size_t t = 0; t < targets.size(); ++t) {
    EXPECT_NEAR(std::sqrt(tre_sq[t] / trials), (*predicted)[t], 0.08 * (*predicted)[t]) << "target " << t;
  }
  EXPECT_GT((*predicted)[1], (*predicted)[0]);  // further from the fiducials' centroid: worse
}

TEST(PairedPoint, LeaveOneOutFindsTheBadFiducial) {
  const auto fixed = fiducials();
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : fixed) moving.push_back(known().inverse() * p);
  moving[2] += Eigen::Vector3d(6, 0, 0);  // mislocalized
  const auto r = register_paired_points(fixed, moving);
  ASSERT_TRUE(r);
  const auto worst = std::max_element(r->leave_one_out_mm.begin(), r->leave_one_out_mm.end()) - r->leave_one_out_mm.begin();
  EXPECT_EQ(worst, 2);
  EXPECT_GT(r->leave_one_out_mm[2], 5.0);
}

TEST(PairedPoint, WeightsDownweightAFiducial) {
  const auto fixed = fiducials();
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : fixed) moving.push_back(known().inverse() * p);
  moving[2] += Eigen::Vector3d(6, 0, 0);
  const std::vector<double> w{1, 1, 1e-9, 1, 1, 1};
  const auto r = register_paired_points(fixed, moving, w);
  ASSERT_TRUE(r);
  EXPECT_LT(translation_distance_mm(r->T_fixed_moving, known()), 1e-3);
}

TEST(PairedPoint, DegenerateAndBadInput) {
  std::vector<Eigen::Vector3d> line{{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {30, 0, 0}};
  const auto collinear = register_paired_points(line, line);
  ASSERT_FALSE(collinear);
  EXPECT_EQ(collinear.error().code, Errc::ill_conditioned);
  EXPECT_NE(collinear.error().message.find("collinear"), std::string::npos);
  std::vector<Eigen::Vector3d> nearly{{0, 0, 0}, {50, 0, 0}, {100, 0.5, 0}, {150, 0, 0.5}};
  const auto weak = register_paired_points(nearly, nearly);
  ASSERT_TRUE(weak);
  EXPECT_FALSE(weak->warnings.empty());
  const auto fixed = fiducials();
  EXPECT_EQ(register_paired_points(std::span(fixed).first(2), std::span(fixed).first(2)).error().code, Errc::invalid_argument);
  EXPECT_EQ(register_paired_points(fixed, std::span(fixed).first(5)).error().code, Errc::invalid_argument);
  auto nan = fixed;
  nan[3].y() = std::nan("");
  EXPECT_NE(register_paired_points(fixed, nan).error().message.find("moving point 3"), std::string::npos);
  const std::vector<double> negative{1, 1, -1, 1, 1, 1};
  EXPECT_FALSE(register_paired_points(fixed, fixed, negative));
  const auto three = register_paired_points(std::span(fixed).first(3), std::span(fixed).first(3));
  ASSERT_TRUE(three);
  EXPECT_FALSE(three->warnings.empty());  // 3 fiducials: FRE says nothing
  EXPECT_FALSE(predict_tre_mm(line, fixed, 1.0));
}

}  // namespace
}  // namespace ignav::registration
