// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/rigid.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace ignav {
namespace {

constexpr unsigned kSeed = 20261214;
constexpr double kPi = std::numbers::pi;

/// Rotation vectors over the edge cases: identity, near-identity, near-pi, exactly pi, random.
std::vector<Eigen::Vector3d> rotation_samples() {
  std::vector<Eigen::Vector3d> out{
      Eigen::Vector3d::Zero(),
      Eigen::Vector3d(1e-9, 0, 0),
      Eigen::Vector3d(0, -1e-9, 2e-9),
      Eigen::Vector3d(1e-5, 3e-5, -2e-5),
      Eigen::Vector3d(0, 0, kPi - 1e-9),
      Eigen::Vector3d(kPi - 1e-7, 0, 0),
      Eigen::Vector3d(1, 1, 1).normalized() * (kPi - 1e-6),
      Eigen::Vector3d(0, kPi, 0),
  };
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, kPi - 1e-3);
  for (int i = 0; i < 40; ++i) {
    out.push_back(Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * angle(rng));
  }
  return out;
}

class So3Samples : public ::testing::TestWithParam<Eigen::Vector3d> {};

TEST_P(So3Samples, ExpIsARotation) {
  const Eigen::Matrix3d R = so3_exp(GetParam());
  EXPECT_TRUE(is_rotation(R, 1e-12)) << R;
}

TEST_P(So3Samples, LogInvertsExp) {
  const Eigen::Vector3d omega = GetParam();
  const Eigen::Vector3d back = so3_log(so3_exp(omega));
  if (std::abs(omega.norm() - kPi) < 1e-6) {
    // At pi the axis sign is ambiguous: omega and -omega are the same rotation.
    EXPECT_LT((so3_exp(back) - so3_exp(omega)).norm(), 1e-9);
    EXPECT_NEAR(back.norm(), omega.norm(), 1e-6);
  } else {
    EXPECT_LT((back - omega).norm(), 1e-9 * std::max(1.0, omega.norm())) << omega.transpose();
  }
}

TEST_P(So3Samples, ExpMatchesEigenAngleAxis) {
  const Eigen::Vector3d omega = GetParam();
  const double theta = omega.norm();
  const Eigen::Matrix3d expected =
      theta == 0 ? Eigen::Matrix3d::Identity()
                 : Eigen::Matrix3d(Eigen::AngleAxisd(theta, omega / theta).toRotationMatrix());
  EXPECT_LT((so3_exp(omega) - expected).norm(), 1e-12);
}

TEST_P(So3Samples, Se3LogInvertsExp) {
  const Eigen::Vector3d omega = GetParam();
  Vector6d xi;
  xi << 120.0, -35.5, 1800.0, omega;
  const Rigid3 T = se3_exp(xi);
  const Rigid3 back = se3_exp(se3_log(T));
  EXPECT_LT(translation_distance_mm(back, T), 1e-6);
  EXPECT_LT(rotation_angle_rad(back, T), 1e-9);
  if (omega.norm() < kPi - 1e-3) {
    EXPECT_LT((se3_log(T) - xi).norm(), 1e-6);
  }
}

TEST_P(So3Samples, QuaternionAndAxisAngleRoundTrip) {
  const Eigen::Matrix3d R = so3_exp(GetParam());
  const auto from_q = rotation_from_quaternion(quaternion_from_rotation(R));
  ASSERT_TRUE(from_q);
  EXPECT_LT((*from_q - R).norm(), 1e-12);
  EXPECT_GE(quaternion_from_rotation(R).w(), 0.0);
  const AxisAngle aa = axis_angle_from_rotation(R);
  EXPECT_NEAR(aa.axis.norm(), 1.0, 1e-12);
  EXPECT_GE(aa.angle_rad, 0.0);
  EXPECT_LE(aa.angle_rad, kPi + 1e-12);
  const auto from_aa = rotation_from_axis_angle(aa.axis, aa.angle_rad);
  ASSERT_TRUE(from_aa);
  EXPECT_LT((*from_aa - R).norm(), 1e-9);
}

TEST_P(So3Samples, ComposeAndInvertAreGroupOperations) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(GetParam());
  T.translation() = Eigen::Vector3d(-40, 25, -1500);
  const Rigid3 I = compose(T, invert(T));
  EXPECT_LT(translation_distance_mm(I, Rigid3::Identity()), 1e-9);
  EXPECT_LT(rotation_angle_rad(I, Rigid3::Identity()), 1e-12);
  EXPECT_LT((invert(T).matrix() - T.inverse().matrix()).norm(), 1e-9);
  EXPECT_TRUE(is_rigid(T.matrix()));
}

INSTANTIATE_TEST_SUITE_P(EdgeAndRandom, So3Samples, ::testing::ValuesIn(rotation_samples()));

TEST(Rigid, RotationAngleDistance) {
  Rigid3 a = Rigid3::Identity();
  Rigid3 b = Rigid3::Identity();
  b.linear() = so3_exp(Eigen::Vector3d(0, 0, 0.3));
  b.translation() = Eigen::Vector3d(3, 4, 0);
  EXPECT_NEAR(rotation_angle_rad(a, b), 0.3, 1e-12);
  EXPECT_NEAR(translation_distance_mm(a, b), 5.0, 1e-12);
}

TEST(Rigid, OrthonormalizeRepairsDriftAndReflections) {
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> n(0.0, 1e-4);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.4, -1.2, 2.0));
  Eigen::Matrix3d noisy = R;
  for (int i = 0; i < 9; ++i) noisy(i / 3, i % 3) += n(rng);
  EXPECT_FALSE(is_rotation(noisy, 1e-6));
  const Eigen::Matrix3d fixed = orthonormalize(noisy);
  EXPECT_TRUE(is_rotation(fixed, 1e-12));
  EXPECT_LT(rotation_angle_rad(Eigen::Matrix3d(fixed.transpose() * R)), 1e-3);
  EXPECT_TRUE(is_rotation(orthonormalize(-Eigen::Matrix3d::Identity()), 1e-12));
}

TEST(Rigid, ToRigidRejectsNonRigidInput) {
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 1.1;
  const auto r = to_rigid(scaled);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::invalid_argument);
  EXPECT_NE(r.error().message.find("not rigid"), std::string::npos);

  Eigen::Matrix4d reflection = Eigen::Matrix4d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(to_rigid(reflection));

  Eigen::Matrix4d nan = Eigen::Matrix4d::Identity();
  nan(1, 3) = std::nan("");
  EXPECT_FALSE(to_rigid(nan));

  Eigen::Matrix4d projective = Eigen::Matrix4d::Identity();
  projective(3, 0) = 0.5;
  EXPECT_FALSE(to_rigid(projective));
}

TEST(Rigid, BadQuaternionAndAxisAreErrors) {
  EXPECT_FALSE(rotation_from_quaternion(Eigen::Quaterniond(0, 0, 0, 0)));
  EXPECT_FALSE(rotation_from_quaternion(Eigen::Quaterniond(std::nan(""), 0, 0, 1)));
  EXPECT_FALSE(rotation_from_axis_angle(Eigen::Vector3d::Zero(), 1.0));
  EXPECT_FALSE(rotation_from_axis_angle(Eigen::Vector3d::UnitZ(), std::numeric_limits<double>::infinity()));
}

TEST(RotationMean, RecoversTheCentreOfNoisyRotations) {
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> n(0.0, 0.05);  // rad per axis
  const Eigen::Matrix3d R_true = so3_exp(Eigen::Vector3d(0.3, -2.0, 1.1));
  std::vector<Eigen::Matrix3d> samples;
  for (int i = 0; i < 2000; ++i) samples.push_back(R_true * so3_exp(Eigen::Vector3d(n(rng), n(rng), n(rng))));
  const auto mean = mean_rotation(samples);
  ASSERT_TRUE(mean) << mean.error().message;
  // Standard error of the mean ~ 0.05 / sqrt(2000) = 1.1e-3 rad per axis; 5e-3 is > 4 sigma.
  EXPECT_LT(rotation_angle_rad(Eigen::Matrix3d(mean->R.transpose() * R_true)), 5e-3);
  EXPECT_TRUE(is_rotation(mean->R, 1e-12));
}

TEST(RotationMean, IsInvariantUnderLeftMultiplication) {
  std::mt19937 rng(kSeed + 1);
  std::normal_distribution<double> n(0.0, 0.4);
  std::vector<Eigen::Matrix3d> samples;
  std::vector<Eigen::Matrix3d> moved;
  const Eigen::Matrix3d R_change = so3_exp(Eigen::Vector3d(0, 0, kPi - 1e-9));
  for (int i = 0; i < 50; ++i) {
    samples.push_back(so3_exp(Eigen::Vector3d(n(rng), n(rng), n(rng))));
    moved.push_back(R_change * samples.back());
  }
  const auto a = mean_rotation(samples);
  const auto b = mean_rotation(moved);
  ASSERT_TRUE(a && b);
  EXPECT_LT((R_change * a->R - b->R).norm(), 1e-9);
}

TEST(RotationMean, WeightsAndBadInput) {
  const std::vector<Eigen::Matrix3d> two{Eigen::Matrix3d::Identity(), so3_exp(Eigen::Vector3d(0, 0, 1.0))};
  const std::vector<double> all_on_second{0.0, 1.0};
  const auto weighted = mean_rotation(two, all_on_second);
  ASSERT_TRUE(weighted);
  EXPECT_LT((weighted->R - two[1]).norm(), 1e-12);

  EXPECT_EQ(mean_rotation({}).error().code, Errc::invalid_argument);
  const std::vector<double> one_weight{1.0};
  EXPECT_EQ(mean_rotation(two, one_weight).error().code, Errc::invalid_argument);
  const std::vector<double> negative{1.0, -1.0};
  EXPECT_EQ(mean_rotation(two, negative).error().code, Errc::invalid_argument);
  // Identity and a half turn about z and about x and their product: the sum is the zero matrix.
  const std::vector<Eigen::Matrix3d> cancel{Eigen::Matrix3d::Identity(), so3_exp(Eigen::Vector3d(kPi, 0, 0)),
                                            so3_exp(Eigen::Vector3d(0, kPi, 0)), so3_exp(Eigen::Vector3d(0, 0, kPi))};
  const auto none = mean_rotation(cancel);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::ill_conditioned);
}

}  // namespace
}  // namespace ignav
