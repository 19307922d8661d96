// SPDX-License-Identifier: BSD-3-Clause
// Hand-eye calibration against cv::calibrateHandEye in the same run: 32 noisy stations (0.1 deg,
// 0.3 mm on the camera), the same solver on both sides, each reporting its error against the truth.
#include <random>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "ignav/calibration/hand_eye.hpp"
#include "ignav/core/rigid.hpp"

namespace {

using namespace ignav;

Rigid3 pose(const Eigen::Vector3d& w, const Eigen::Vector3d& t) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(w);
  T.translation() = t;
  return T;
}

const Rigid3 kX = pose(Eigen::Vector3d(0.3, -2.1, 0.9), Eigen::Vector3d(42, -17, 95));

struct Stations {
  std::vector<Rigid3> G, C;
  std::vector<cv::Mat> Rg, tg, Rc, tc;
};

const Stations& stations() {
  static const Stations s = [] {
    Stations out;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> g(0.0, 1.0);
    const Rigid3 base_target = pose(Eigen::Vector3d(0.1, 0.2, -0.4), Eigen::Vector3d(600, 50, -20));
    for (int i = 0; i < 32; ++i) {
      const Rigid3 G = pose(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.9, Eigen::Vector3d(400 + 150 * u(rng), 150 * u(rng), 300 + 150 * u(rng)));
      const Rigid3 C = kX.inverse() * G.inverse() * base_target *
                       pose(Eigen::Vector3d(g(rng), g(rng), g(rng)) * 0.1 * std::numbers::pi / 180, Eigen::Vector3d(g(rng), g(rng), g(rng)) * 0.3);
      out.G.push_back(G);
      out.C.push_back(C);
      cv::Mat R1, R2;
      cv::eigen2cv(Eigen::Matrix3d(G.linear()), R1);
      cv::eigen2cv(Eigen::Matrix3d(C.linear()), R2);
      out.Rg.push_back(R1);
      out.Rc.push_back(R2);
      out.tg.push_back((cv::Mat_<double>(3, 1) << G.translation().x(), G.translation().y(), G.translation().z()));
      out.tc.push_back((cv::Mat_<double>(3, 1) << C.translation().x(), C.translation().y(), C.translation().z()));
    }
    return out;
  }();
  return s;
}

void report(benchmark::State& state, const Rigid3& X) {
  state.counters["rot_err_deg"] = rotation_angle_rad(X, kX) * 180 / std::numbers::pi;
  state.counters["trans_err_mm"] = translation_distance_mm(X, kX);
}

void ours(benchmark::State& state, calibration::HandEyeMethod m) {
  const Stations& s = stations();
  Rigid3 X;
  for (auto _ : state) {
    auto r = calibration::calibrate_hand_eye(s.G, s.C, m);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    X = r->T_gripper_camera;
  }
  report(state, X);
}

void opencv(benchmark::State& state, cv::HandEyeCalibrationMethod m) {
  const Stations& s = stations();
  cv::Mat R, t;
  for (auto _ : state) cv::calibrateHandEye(s.Rg, s.tg, s.Rc, s.tc, R, t, m);
  Rigid3 X = Rigid3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()(r) = t.at<double>(r);
  }
  report(state, X);
}

void BM_HandEyeTsai_Ours(benchmark::State& s) { ours(s, calibration::HandEyeMethod::tsai_lenz); }
void BM_HandEyeTsai_OpenCv(benchmark::State& s) { opencv(s, cv::CALIB_HAND_EYE_TSAI); }
void BM_HandEyePark_Ours(benchmark::State& s) { ours(s, calibration::HandEyeMethod::park_martin); }
void BM_HandEyePark_OpenCv(benchmark::State& s) { opencv(s, cv::CALIB_HAND_EYE_PARK); }
void BM_HandEyeHoraud_Ours(benchmark::State& s) { ours(s, calibration::HandEyeMethod::horaud_dornaika); }
void BM_HandEyeHoraud_OpenCv(benchmark::State& s) { opencv(s, cv::CALIB_HAND_EYE_HORAUD); }
void BM_HandEyeAndreff_Ours(benchmark::State& s) { ours(s, calibration::HandEyeMethod::andreff); }
void BM_HandEyeAndreff_OpenCv(benchmark::State& s) { opencv(s, cv::CALIB_HAND_EYE_ANDREFF); }
void BM_HandEyeDaniilidis_Ours(benchmark::State& s) { ours(s, calibration::HandEyeMethod::daniilidis); }
void BM_HandEyeDaniilidis_OpenCv(benchmark::State& s) { opencv(s, cv::CALIB_HAND_EYE_DANIILIDIS); }
void BM_HandEyeShiuAhmad_Only(benchmark::State& s) { ours(s, calibration::HandEyeMethod::shiu_ahmad); }
void BM_HandEyeWang_Only(benchmark::State& s) { ours(s, calibration::HandEyeMethod::wang); }
void BM_HandEyeChouKamel_Only(benchmark::State& s) { ours(s, calibration::HandEyeMethod::chou_kamel); }

BENCHMARK(BM_HandEyeTsai_Ours)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeTsai_OpenCv)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyePark_Ours)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyePark_OpenCv)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeHoraud_Ours)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeHoraud_OpenCv)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeAndreff_Ours)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeAndreff_OpenCv)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeDaniilidis_Ours)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeDaniilidis_OpenCv)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeShiuAhmad_Only)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeWang_Only)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandEyeChouKamel_Only)->Unit(benchmark::kMicrosecond);

}  // namespace
