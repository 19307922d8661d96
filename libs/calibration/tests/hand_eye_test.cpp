// SPDX-License-Identifier: BSD-3-Clause
// Hand-eye calibration: every solver on exact stations (four, as in OpenCV's regression case that
// breaks some of its own solvers), on noisy ones, and refusing a single rotation axis.
#include "ignav/calibration/hand_eye.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/transform_io.hpp"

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

/// OpenCV 4.6's cv::calibrateHandEye on the same stations: the largest |X_opencv - X| entry.
double opencv_error(const Stations& s, int method, const Eigen::Matrix4d& truth = kX.matrix()) {
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (std::size_t i = 0; i < s.G.size(); ++i) {
    cv::Mat R1, R2;
    cv::eigen2cv(Eigen::Matrix3d(s.G[i].linear()), R1);
    cv::eigen2cv(Eigen::Matrix3d(s.C[i].linear()), R2);
    Rg.push_back(R1);
    Rc.push_back(R2);
    tg.push_back((cv::Mat_<double>(3, 1) << s.G[i].translation().x(), s.G[i].translation().y(), s.G[i].translation().z()));
    tc.push_back((cv::Mat_<double>(3, 1) << s.C[i].translation().x(), s.C[i].translation().y(), s.C[i].translation().z()));
  }
  cv::Mat R, t;
  cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, static_cast<cv::HandEyeCalibrationMethod>(method));
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X(r, c) = R.at<double>(r, c);
    X(r, 3) = t.at<double>(r);
  }
  return (X - truth).cwiseAbs().maxCoeff();
}

/// Exact stations with the given rotation vectors, the gripper at (400, 0, 300) + lever . w.
Stations exact_stations(const std::vector<Eigen::Vector3d>& rotations, const Eigen::Vector3d& lever) {
  Stations s;
  for (const auto& w : rotations) {
    const Rigid3 G = pose(w, Eigen::Vector3d(400, 0, 300) + lever.cwiseProduct(w));
    s.G.push_back(G);
    s.C.push_back(kX.inverse() * G.inverse() * kBaseTarget);
  }
  return s;
}

void expect_every_solver_exact(const Stations& s) {
  for (HandEyeMethod m : all_hand_eye_methods()) {
    const auto r = calibrate_hand_eye(s.G, s.C, m);
    ASSERT_TRUE(r) << to_string(m);
    EXPECT_LT((r->T_gripper_camera.matrix() - kX.matrix()).cwiseAbs().maxCoeff(), 1e-9) << to_string(m);
  }
}

TEST(HandEye, ExactWhereOpenCv46Fails) {
  // Four exact stations whose motions turn by more than 90 degrees: a quaternion's scalar part
  // changes sign between the gripper's and the camera's motion unless the signs are aligned, and
  // near-half-turns make Tsai's modified Rodrigues vectors ill-conditioned. OpenCV 4.6 (before
  // opencv/opencv#24897) breaks on such data; every ignav solver recovers X to 1e-9. OpenCV's
  // errors are printed for the record, not asserted: the test is about ours, and it must not fail
  // on the day Debian ships an OpenCV with the fix.
  const Stations s = exact_stations({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2.6, 0.3, 0.1), Eigen::Vector3d(-0.4, 2.9, 0.2),
                                     Eigen::Vector3d(0.5, -0.3, 3.0)},
                                    Eigen::Vector3d(40, 30, 20));
  expect_every_solver_exact(s);
  const char* names[] = {"TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"};
  for (int m = 0; m < 5; ++m) std::printf("OpenCV %s: largest entry error %.3g\n", names[m], opencv_error(s, m));
}

/// The stations of OpenCV's own regression test for issue 24871 (tests/data/handeye/), as Rigid3.
std::vector<Rigid3> read_stations(const std::string& name) {
  const auto m = io::read_matrices(std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "handeye" / name);
  EXPECT_TRUE(m) << name << ": " << (m ? "" : m.error().message);
  std::vector<Rigid3> out;
  if (m) {
    for (const Eigen::Matrix4d& T : *m) out.emplace_back(T);
  }
  return out;
}

TEST(HandEye, OpenCvRegressionCase24871) {
  // Four exact stations from OpenCV's calib3d test `regression_24871` (translations in mm here):
  // OpenCV 4.6's Tsai, Horaud and Daniilidis solvers return a wrong X on them. X is known: a
  // permutation rotation and (100, 200, 300) mm. Every ignav solver recovers it to 1e-9 (rotation
  // entries, and translation in the source's metres).
  Stations s;
  s.G = read_stations("opencv_24871_base_gripper.txt");
  s.C = read_stations("opencv_24871_camera_target.txt");
  ASSERT_EQ(s.G.size(), 4u);
  ASSERT_EQ(s.C.size(), 4u);
  Eigen::Matrix4d X;
  X << 0, 0, -1, 100, 1, 0, 0, 200, 0, -1, 0, 300, 0, 0, 0, 1;
  for (HandEyeMethod m : all_hand_eye_methods()) {
    const auto r = calibrate_hand_eye(s.G, s.C, m);
    ASSERT_TRUE(r) << to_string(m) << ": " << r.error().message;
    const Eigen::Matrix4d E = r->T_gripper_camera.matrix() - X;
    const double rotation = E.topLeftCorner<3, 3>().cwiseAbs().maxCoeff(), translation_m = E.col(3).cwiseAbs().maxCoeff() / 1000;
    std::printf("ignav %-16s rotation %.2g, translation %.2g m\n", std::string(to_string(m)).c_str(), rotation, translation_m);
    EXPECT_LT(rotation, 1e-9) << to_string(m);
    EXPECT_LT(translation_m, 1e-9) << to_string(m);
  }
  // OpenCV on the same stations, for the record (a later OpenCV that fixed them passes too).
  const char* names[] = {"TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"};
  for (int m = 0; m < 5; ++m) std::printf("OpenCV %-10s largest entry error %.3g\n", names[m], opencv_error(s, m, X));
}

TEST(HandEye, ExactHalfTurns) {
  // Motions of exactly 180 degrees, whose axes have no sign of their own: the axis-based solvers
  // (Shiu-Ahmad, Wang) take the sign from the other motions; the quaternion ones align signs.
  const double pi = std::numbers::pi;
  expect_every_solver_exact(exact_stations({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(pi, 0, 0), Eigen::Vector3d(0, pi, 0),
                                            Eigen::Vector3d(0.6 * pi, 0.8 * pi, 0), Eigen::Vector3d(0.3, -0.5, 1.1)},
                                           Eigen::Vector3d(30, 20, -10)));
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

TEST(HandEye, LeaveOneOutSpotsTheBadStation) {
  Stations s = stations(12, 6, 0.05, 0.2);
  s.C[5].translation() += Eigen::Vector3d(8, 0, 0);  // one station's camera pose is 8 mm off
  const auto loo = hand_eye_leave_one_out_mm(s.G, s.C, HandEyeMethod::park_martin);
  ASSERT_TRUE(loo) << loo.error().message;
  ASSERT_EQ(loo->size(), 12u);
  const auto worst = std::max_element(loo->begin(), loo->end()) - loo->begin();
  EXPECT_EQ(worst, 5);
  EXPECT_GT((*loo)[5], 5.0);
  EXPECT_FALSE(hand_eye_leave_one_out_mm(std::span(s.G).first(3), std::span(s.C).first(3), HandEyeMethod::park_martin));
}

TEST(RobotWorldHandEye, RecoversXAndZ) {
  const Stations exact = stations(5, 3);
  const auto r = calibrate_robot_world_hand_eye(exact.G, exact.C);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LT((r->T_gripper_camera.matrix() - kX.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((r->T_base_target.matrix() - kBaseTarget.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // Noisy: 0.1 deg and 0.3 mm on the camera, 15 stations, 10 seeds (worst seen 0.15 deg, 0.7 mm).
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const Stations s = stations(15, seed, 0.1, 0.3);
    const auto n = calibrate_robot_world_hand_eye(s.G, s.C);
    ASSERT_TRUE(n);
    EXPECT_LT(rotation_angle_rad(n->T_gripper_camera, kX) * 180 / std::numbers::pi, 0.5) << seed;
    EXPECT_LT(translation_distance_mm(n->T_gripper_camera, kX), 3.0) << seed;
    EXPECT_LT(translation_distance_mm(n->T_base_target, kBaseTarget), 3.0) << seed;
  }
  EXPECT_FALSE(calibrate_robot_world_hand_eye(std::span(exact.G).first(2), std::span(exact.C).first(2)));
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
