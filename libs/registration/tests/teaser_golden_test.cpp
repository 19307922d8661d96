// SPDX-License-Identifier: BSD-3-Clause
// Robust paired-point registration against TEASER++'s published benchmark
// (tests/data/teaser_registration/EXPECTED.md): scale, rotation and translation from putative
// correspondences with up to 90 % outliers, and the inliers found.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/registration/robust_paired.hpp"

namespace ignav::registration {
namespace {

const std::filesystem::path kDir = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "teaser_registration";

std::vector<double> numbers(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<double> out;
  for (std::string token; std::getline(in, token, '\n');) {
    std::replace(token.begin(), token.end(), ',', ' ');
    std::istringstream row(token);
    for (double v; row >> v;) out.push_back(v);
  }
  return out;
}

double noise_bound(const std::filesystem::path& dir) {
  std::ifstream in(dir / "parameters.txt");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Noise Bound:", 0) == 0) return std::stod(line.substr(12));
  }
  return 0;
}

struct Case {
  std::vector<Eigen::Vector3d> src, dst;
  double s = 0, bound = 0;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

Case load(int n) {
  const auto dir = kDir / "benchmark" / ("benchmark_" + std::to_string(n));
  Case c;
  auto src = io::read_mesh(dir / "src.ply");
  auto dst = io::read_mesh(dir / "dst.ply");
  EXPECT_TRUE(src && dst) << dir;
  if (!src || !dst) return c;
  c.src = src->points;
  c.dst = dst->points;
  c.s = numbers(dir / "s_ref.csv").at(0);
  const auto R = numbers(dir / "R_ref.csv"), t = numbers(dir / "t_ref.csv");
  for (int k = 0; k < 9; ++k) c.R(k / 3, k % 3) = R.at(static_cast<std::size_t>(k));
  c.t = Eigen::Vector3d(t.at(0), t.at(1), t.at(2));
  c.bound = noise_bound(dir);
  return c;
}

double angle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return std::acos(std::clamp(((A.transpose() * B).trace() - 1) / 2, -1.0, 1.0));
}

TEST(TeaserGolden, ScaleRotationTranslationAndInliersFromEveryBenchmarkCase) {
  const std::size_t expected_inliers[] = {10, 9, 7, 25, 10, 10};
  for (int n = 1; n <= 6; ++n) {
    const Case c = load(n);
    ASSERT_EQ(c.src.size(), c.dst.size());
    ASSERT_GT(c.bound, 0);
    const auto r = register_paired_points_robust(c.dst, c.src, {.noise_bound_mm = c.bound, .estimate_scale = true});
    ASSERT_TRUE(r) << "case " << n << ": " << r.error().message;
    const double tol_s = n < 6 ? 1e-5 : 1e-2, tol_r = n < 6 ? 1e-5 : 1e-2, tol_t = n < 6 ? 1e-5 : 2e-2;
    EXPECT_NEAR(r->scale, c.s, tol_s) << "case " << n;
    EXPECT_LT(angle(r->T_fixed_moving.linear(), c.R), tol_r) << "case " << n;
    EXPECT_LT((r->T_fixed_moving.translation() - c.t).norm(), tol_t) << "case " << n;
    EXPECT_EQ(r->inliers.size(), expected_inliers[n - 1]) << "case " << n;
  }
}

TEST(TeaserGolden, RotationOnlyCase) {
  std::ifstream in(kDir / "rotation_only_src.csv");
  std::stringstream text;
  text << in.rdbuf();
  const auto src = io::parse_xyz(text.str());
  ASSERT_TRUE(src) << src.error().message;
  ASSERT_EQ(src->size(), 200u);
  Eigen::Matrix3d R;
  R << 0.997379773225804, -0.019905935977315, -0.069551000516966, 0.013777311189888, 0.996068297974922, -0.087510750572249,
      0.071019530105605, 0.086323226782879, 0.993732623426126;
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : *src) dst.push_back(R * p);
  const auto r = register_paired_points_robust(dst, *src, {.noise_bound_mm = 0.0067364, .estimate_scale = false});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_LT(angle(r->T_fixed_moving.linear(), R), 1e-5);
  EXPECT_EQ(r->inliers.size(), 200u);
}

TEST(RobustPaired, SeededOutliersOverASweep) {
  // 30 fiducials, 40 % of them swapped for random points, 0.3 mm noise: every true pair is kept and
  // the transform lands within 0.3 deg and 0.5 mm over 20 seeds (worst seen 0.1 deg, 0.2 mm).
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-80, 80);
    std::normal_distribution<double> g(0, 0.3);
    Rigid3 T = Rigid3::Identity();
    T.linear() = Eigen::AngleAxisd(0.2 * seed, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(10, -40, 25);
    std::vector<Eigen::Vector3d> fixed, moving;
    std::vector<std::size_t> truth;
    for (std::size_t i = 0; i < 30; ++i) {
      const Eigen::Vector3d m(u(rng), u(rng), u(rng));
      moving.push_back(m);
      if (i % 5 < 2) {
        fixed.emplace_back(u(rng), u(rng), u(rng));
      } else {
        fixed.push_back(T * m + Eigen::Vector3d(g(rng), g(rng), g(rng)));
        truth.push_back(i);
      }
    }
    const auto r = register_paired_points_robust(fixed, moving, {.noise_bound_mm = 1.5});
    ASSERT_TRUE(r) << r.error().message;
    for (auto i : truth) EXPECT_TRUE(std::binary_search(r->inliers.begin(), r->inliers.end(), i)) << seed << " pair " << i;
    EXPECT_LE(r->inliers.size(), truth.size() + 1) << seed;
    EXPECT_LT(Eigen::AngleAxisd(r->T_fixed_moving.linear().transpose() * T.linear()).angle() * 180 / std::numbers::pi, 0.3) << seed;
    EXPECT_LT((r->T_fixed_moving.translation() - T.translation()).norm(), 0.5) << seed;
    EXPECT_DOUBLE_EQ(r->scale, 1.0);
  }
}

TEST(RobustPaired, BadInput) {
  const std::vector<Eigen::Vector3d> a{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, line{{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {30, 0, 0}};
  EXPECT_EQ(register_paired_points_robust(a, std::span(a).first(2)).error().code, Errc::invalid_argument);
  EXPECT_EQ(register_paired_points_robust(a, a, {.noise_bound_mm = 0}).error().code, Errc::invalid_argument);
  EXPECT_EQ(register_paired_points_robust(a, a, {.noise_bound_mm = std::nan("")}).error().code, Errc::invalid_argument);
  std::vector<Eigen::Vector3d> bad = a;
  bad[1].x() = std::nan("");
  EXPECT_EQ(register_paired_points_robust(bad, a).error().code, Errc::invalid_argument);
  EXPECT_EQ(register_paired_points_robust(line, line).error().code, Errc::ill_conditioned);
  // Nothing consistent: every distance differs by far more than the bound.
  const std::vector<Eigen::Vector3d> far{{0, 0, 0}, {100, 0, 0}, {0, 300, 0}};
  EXPECT_EQ(register_paired_points_robust(far, a, {.noise_bound_mm = 0.1}).error().code, Errc::ill_conditioned);
}

}  // namespace
}  // namespace ignav::registration
