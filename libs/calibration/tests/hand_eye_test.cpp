// SPDX-License-Identifier: BSD-3-Clause
// Hand-eye calibration: every solver on exact stations (four, as in OpenCV's regression case that
// breaks some of its own solvers), on noisy ones, and refusing a single rotation axis.
#include "ignav/calibration/hand_eye.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {
namespace {

Rigid3 pose(const Eigen::Vector3d& w, const Eigen::Vector3d& t) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(w);
  T.translation() = t;
  return T;
}

const Rigid3 kX = pose(Eigen::Vector3d(0.3, -2.1, 0.9), Eigen::Vector3d(42, -17, 95));      // T_gripper_camera
const Rigid3 kBaseTarget = pose(Eigen::Vector3d(0.1, 0.2, -0.4), Eigen::Vector3d(600, 50, -20));

struct Stations {
  std::vector<Rigid3> G, C;
};

Stations stations(std::size_t n, std::uint32_t seed, double noise_deg = 0, double noise_mm = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Stations s;
  for (std::size_t i = 0; i < n; ++i) {
    const Rigid3 G = pose(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.9, Eigen::Vector3d(400 + 150 * u(rng), 150 * u(rng), 300 + 150 * u(rng)));
    Rigid3 C = kX.inverse() * G.inverse() * kBaseTarget;  // the target as the camera sees it
    C = C * pose(Eigen::Vector3d(g(rng), g(rng), g(rng)) * noise_deg * std::numbers::pi / 180,
                 Eigen::Vector3d(g(rng), g(rng), g(rng)) * noise_mm);
    s.G.push_back(G);
    s.C.push_back(C);
  }
  return s;
}

TEST(HandEye, EverySolverRecoversXExactlyFromFourStations) {
  const Stations s = stations(4, 1);
  for (HandEyeMethod m : all_hand_eye_methods()) {
    const auto r = calibrate_hand_eye(s.G, s.C, m);
    ASSERT_TRUE(r) << to_string(m) << ": " << r.error().message;
    EXPECT_LT((r->T_gripper_camera.matrix() - kX.matrix()).cwiseAbs().maxCoeff(), 1e-9) << to_string(m);
    EXPECT_LT(r->rotation_rms_deg, 1e-7) << to_string(m);
    EXPECT_EQ(r->motions, 6u);
  }
}

TEST(HandEye, NoisyStationsOverASweepOfSeeds) {
  // 0.1 deg and 0.3 mm of camera pose noise, 15 stations: over 10 seeds every solver lands within
  // 0.5 deg and 3 mm (sized from this sweep; the worst seen was 0.25 deg and 1.3 mm).
  double worst_deg = 0, worst_mm = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const Stations s = stations(15, seed, 0.1, 0.3);
    for (HandEyeMethod m : all_hand_eye_methods()) {
      const auto r = calibrate_hand_eye(s.G, s.C, m);
      ASSERT_TRUE(r) << to_string(m);
      worst_deg = std::max(worst_deg, rotation_angle_rad(r->T_gripper_camera, kX) * 180 / std::numbers::pi);
      worst_mm = std::max(worst_mm, translation_distance_mm(r->T_gripper_camera, kX));
      EXPECT_LT(rotation_angle_rad(r->T_gripper_camera, kX) * 180 / std::numbers::pi, 0.5) << to_string(m) << " seed " << seed;
      EXPECT_LT(translation_distance_mm(r->T_gripper_camera, kX), 3.0) << to_string(m) << " seed " << seed;
    }
  }
  std::printf("worst over seeds and solvers: %.3f deg, %.3f mm\n", worst_deg, worst_mm);
}

TEST(HandEye, RefusesASingleAxisAndBadInput) {
  Stations s;
  for (int i = 0; i < 6; ++i) {
    const Rigid3 G = pose(Eigen::Vector3d(0, 0, 0.3 * i), Eigen::Vector3d(400, 10.0 * i, 300));
    s.G.push_back(G);
    s.C.push_back(kX.inverse() * G.inverse() * kBaseTarget);
  }
  const auto r = calibrate_hand_eye(s.G, s.C, HandEyeMethod::park_martin);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::ill_conditioned);
  EXPECT_NE(r.error().message.find("two clearly different axes"), std::string::npos);
  const Stations ok = stations(4, 2);
  EXPECT_EQ(calibrate_hand_eye(std::span(ok.G).first(2), std::span(ok.C).first(2), HandEyeMethod::tsai_lenz).error().code,
            Errc::invalid_argument);
  EXPECT_EQ(calibrate_hand_eye(ok.G, std::span(ok.C).first(3), HandEyeMethod::tsai_lenz).error().code, Errc::invalid_argument);
  auto bad = ok;
  bad.C[1].linear() *= 2.0;
  EXPECT_NE(calibrate_hand_eye(bad.G, bad.C, HandEyeMethod::andreff).error().message.find("station 1"), std::string::npos);
}

}  // namespace
}  // namespace ignav::calibration
