// SPDX-License-Identifier: BSD-3-Clause
// Paired-point registration and the FRE/TRE formulas against SciKit-Surgery's published cases
// (tests/data/sksurgery_procrustes/EXPECTED.md), among them real data that yields a reflection
// without the determinant fix.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "ignav/registration/paired_point.hpp"

namespace ignav::registration {
namespace {

const std::filesystem::path kDir = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "sksurgery_procrustes";

/// Rows of six numbers: the first three into `a`, the last three into `b`.
void read_pairs(const std::string& name, std::vector<Eigen::Vector3d>& a, std::vector<Eigen::Vector3d>& b) {
  std::ifstream in(kDir / name);
  ASSERT_TRUE(in) << name;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream row(line);
    double v[6];
    for (double& x : v) row >> x;
    if (!row) continue;
    a.emplace_back(v[0], v[1], v[2]);
    b.emplace_back(v[3], v[4], v[5]);
  }
}

TEST(ProcrustesGolden, BardPelvisRealDataIsARotationNotAReflection) {
  std::vector<Eigen::Vector3d> ct, world;
  read_pairs("bard_reflection_case.txt", ct, world);
  ASSERT_GE(ct.size(), 4u);
  const auto r = register_paired_points(world, ct);  // fixed = world, moving = ct
  ASSERT_TRUE(r) << r.error().message;
  Eigen::Matrix3d expected;
  expected << -0.04933494, -0.01438556, -0.99867869, 0.99212873, 0.11451658, -0.05066094, 0.11509405, -0.99331717, 0.00862266;
  EXPECT_LT((r->T_fixed_moving.linear() - expected).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_NEAR(r->T_fixed_moving.linear().determinant(), 1.0, 1e-12);
  EXPECT_LT((r->T_fixed_moving.translation() - Eigen::Vector3d(-261.5006, -91.3994, -24.7841)).norm(), 1e-3);
  EXPECT_NEAR(r->fre_mm, 4.1971, 1e-4);
}

TEST(ProcrustesGolden, RotationReflectionAndTranslationCases) {
  {
    std::vector<Eigen::Vector3d> fixed, moving;
    read_pairs("rotation_case.txt", fixed, moving);
    const auto r = register_paired_points(fixed, moving);
    ASSERT_TRUE(r);
    Eigen::Matrix3d expected;
    expected << 0.7431, 0, -0.6691, -0.4211, 0.7771, -0.4677, 0.52, 0.6293, 0.5775;
    EXPECT_LT((r->T_fixed_moving.linear() - expected).cwiseAbs().maxCoeff(), 1e-3);
    EXPECT_LT(r->T_fixed_moving.translation().norm(), 1e-3);
    EXPECT_LT(r->fre_mm, 1e-3);
  }
  {
    std::vector<Eigen::Vector3d> fixed, moving;
    read_pairs("reflection_case.txt", fixed, moving);
    const auto r = register_paired_points(fixed, moving);
    ASSERT_TRUE(r);
    EXPECT_LT((r->T_fixed_moving.linear() - Eigen::Vector3d(-1, 1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-7);
    EXPECT_LT(r->T_fixed_moving.translation().norm(), 1e-7);
    EXPECT_LT(r->fre_mm, 1e-7);
  }
  {
    std::vector<Eigen::Vector3d> fixed, moving;
    read_pairs("translation_case.txt", fixed, moving);
    const auto r = register_paired_points(fixed, moving);
    ASSERT_TRUE(r);
    EXPECT_LT((r->T_fixed_moving.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-7);
    EXPECT_LT((r->T_fixed_moving.translation() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-7);
    EXPECT_LT(r->fre_mm, 1e-7);
  }
  const std::vector<Eigen::Vector3d> identity{{0, 1, 0}, {0, 0, 0}, {2, 0, 0}};
  const auto r = register_paired_points(identity, identity);
  ASSERT_TRUE(r);
  EXPECT_LT((r->T_fixed_moving.matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-7);
}

TEST(ProcrustesGolden, FitzpatrickFormulasMatchThePublishedValues) {
  // The source's values are squared-error expectations for mean FLE^2 = 1; ours are RMS (their roots).
  const std::vector<Eigen::Vector3d> a{{1, 1, 0}, {-0.5, 0.5, 0}, {-1, -1, 0}, {0.5, -0.5, 0}};
  const std::vector<Eigen::Vector3d> b{{1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0}};
  const std::vector<Eigen::Vector3d> targets{{0, 0, 0}, {2, 0, 0}};
  const auto ta = predict_tre_mm(a, targets, 1.0);
  ASSERT_TRUE(ta) << ta.error().message;
  EXPECT_NEAR((*ta)[0] * (*ta)[0], 0.25, 1e-9);
  EXPECT_NEAR((*ta)[1] * (*ta)[1], 1.35, 1e-9);
  const auto tb = predict_tre_mm(b, std::span(targets).last(1), 1.0);
  ASSERT_TRUE(tb);
  EXPECT_NEAR((*tb)[0] * (*tb)[0], 0.75, 1e-9);
}

}  // namespace
}  // namespace ignav::registration
