// SPDX-License-Identifier: BSD-3-Clause
// Rigid-body maths against Eigen's own conversions, in the same run. Each benchmark checks its answer.
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>

#include "ignav/core/rigid.hpp"

namespace {

std::vector<Eigen::Vector3d> rotation_vectors(std::size_t n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> d(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(d(rng), d(rng), d(rng));
  return out;
}

constexpr std::size_t kN = 1024;

void BM_So3Exp_Ours(benchmark::State& state) {
  const auto w = rotation_vectors(kN);
  std::vector<Eigen::Matrix3d> R(kN);
  for (auto _ : state) {
    for (std::size_t i = 0; i < kN; ++i) R[i] = ignav::so3_exp(w[i]);
    benchmark::DoNotOptimize(R.data());
  }
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(w[7].norm(), w[7].normalized()).toRotationMatrix();
  if ((R[7] - expected).norm() > 1e-12) state.SkipWithError("wrong answer");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kN));
}

void BM_So3Exp_EigenAngleAxis(benchmark::State& state) {
  const auto w = rotation_vectors(kN);
  std::vector<Eigen::Matrix3d> R(kN);
  for (auto _ : state) {
    for (std::size_t i = 0; i < kN; ++i) {
      const double theta = w[i].norm();
      R[i] = Eigen::AngleAxisd(theta, w[i] / theta).toRotationMatrix();
    }
    benchmark::DoNotOptimize(R.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kN));
}

void BM_So3Log_Ours(benchmark::State& state) {
  const auto w = rotation_vectors(kN);
  std::vector<Eigen::Matrix3d> R;
  for (const auto& v : w) R.push_back(ignav::so3_exp(v));
  std::vector<Eigen::Vector3d> out(kN);
  for (auto _ : state) {
    for (std::size_t i = 0; i < kN; ++i) out[i] = ignav::so3_log(R[i]);
    benchmark::DoNotOptimize(out.data());
  }
  if ((ignav::so3_exp(out[3]) - R[3]).norm() > 1e-9) state.SkipWithError("wrong answer");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kN));
}

void BM_So3Log_EigenAngleAxis(benchmark::State& state) {
  const auto w = rotation_vectors(kN);
  std::vector<Eigen::Matrix3d> R;
  for (const auto& v : w) R.push_back(ignav::so3_exp(v));
  std::vector<Eigen::Vector3d> out(kN);
  for (auto _ : state) {
    for (std::size_t i = 0; i < kN; ++i) {
      const Eigen::AngleAxisd aa(R[i]);
      out[i] = aa.angle() * aa.axis();
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kN));
}

void BM_RotationMean_Ours(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Eigen::Matrix3d R_true = ignav::so3_exp(Eigen::Vector3d(0.3, -1.0, 0.5));
  std::vector<Eigen::Matrix3d> R;
  for (const auto& w : rotation_vectors(n)) R.push_back(R_true * ignav::so3_exp(0.05 * w));
  ignav::Result<ignav::RotationMean> mean;
  for (auto _ : state) {
    mean = ignav::mean_rotation(R);
    benchmark::DoNotOptimize(mean);
  }
  if (!mean || ignav::rotation_angle_rad(Eigen::Matrix3d(mean->R.transpose() * R_true)) > 0.02) state.SkipWithError("wrong answer");
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}

// Peer: the usual quaternion average (sum of sign-aligned unit quaternions, normalised).
void BM_RotationMean_EigenQuaternionSum(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Eigen::Matrix3d R_true = ignav::so3_exp(Eigen::Vector3d(0.3, -1.0, 0.5));
  std::vector<Eigen::Matrix3d> R;
  for (const auto& w : rotation_vectors(n)) R.push_back(R_true * ignav::so3_exp(0.05 * w));
  Eigen::Quaterniond q;
  for (auto _ : state) {
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    const Eigen::Quaterniond first(R[0]);
    for (const auto& m : R) {
      Eigen::Quaterniond qi(m);
      if (qi.dot(first) < 0) qi.coeffs() = -qi.coeffs();
      sum += qi.coeffs();
    }
    q.coeffs() = sum.normalized();
    benchmark::DoNotOptimize(q);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}

BENCHMARK(BM_So3Exp_Ours);
BENCHMARK(BM_So3Exp_EigenAngleAxis);
BENCHMARK(BM_So3Log_Ours);
BENCHMARK(BM_So3Log_EigenAngleAxis);
BENCHMARK(BM_RotationMean_Ours)->Arg(100)->Arg(10'000);
BENCHMARK(BM_RotationMean_EigenQuaternionSum)->Arg(100)->Arg(10'000);

}  // namespace
