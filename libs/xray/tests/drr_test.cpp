// SPDX-License-Identifier: BSD-3-Clause
// DRRs against the analytic line integral through a uniform box, a view that misses, the region of
// interest, the pyramid, and bad input.
#include "ignav/xray/drr.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::xray {
namespace {

/// A water box (0 HU) of n^3 voxels of `spacing` mm, centred on the origin, in air.
Volume water_box(std::size_t n, double spacing) {
  Volume v;
  v.dimensions = {n, n, n};
  v.spacing_mm = Eigen::Vector3d::Constant(spacing);
  v.origin_lps_mm = Eigen::Vector3d::Constant(-0.5 * static_cast<double>(n - 1) * spacing);
  v.voxels.assign(n * n * n, 0.0f);
  return v;
}

/// The length of the segment from a to b inside the axis-aligned box [-h, h]^3, mm.
double chord(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double h) {
  double t0 = 0, t1 = 1;
  for (int ax = 0; ax < 3; ++ax) {
    const double d = b[ax] - a[ax];
    double ta = (-h - a[ax]) / d, tb = (h - a[ax]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0 ? (t1 - t0) * (b - a).norm() : 0.0;
}

TEST(Drr, AUniformBoxIntegratesToMuTimesTheChordOnEveryRay) {
  const Volume box = water_box(40, 2.0);  // 80 mm across
  auto mu = attenuation(box);
  ASSERT_TRUE(mu);
  StandardViewGeometry g;
  g.size_px = {96, 80};
  g.pixel_mm = {2.0, 2.0};
  std::mt19937 rng(5);
  std::normal_distribution<double> small(0, 0.2);
  for (const double angle : {0.0, 90.0, 33.0}) {
    const CarmView v = standard_view("V", angle, g);
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(small(rng), small(rng), small(rng)));
    T.translation() = Eigen::Vector3d(5, -3, 4);
    auto drr = render_drr(*mu, v, T, {.step_mm = 0.5, .roi = std::nullopt});
    ASSERT_TRUE(drr) << drr.error().message;
    double worst = 0;
    for (int row = 0; row < drr->rows; ++row)
      for (int col = 0; col < drr->columns; ++col) {
        const Eigen::Vector3d a = T.inverse() * v.source_mm, b = T.inverse() * pixel_centre(v, col, row);
        const double expected = 0.02 * chord(a, b, 40.0);
        worst = std::max(worst, std::abs(drr->at(col, row) - expected));
      }
    // The border voxels reach the box's faces and the midpoint rule is exact on a uniform field:
    // what is left is float rounding (measured at most 1.8e-6 over the three views, of values up to 2).
    EXPECT_LT(worst, 1e-5) << "angle " << angle;
    EXPECT_NEAR(drr->at(48, 40), 0.02 * chord(T.inverse() * v.source_mm, T.inverse() * pixel_centre(v, 48, 40), 40.0), 1e-3);
  }
}

TEST(Drr, PlaneByPlaneIsExactOnTheBoxAndAgreesWithFineSamplingOnBone) {
  const Volume box = water_box(40, 2.0);
  auto mu = attenuation(box);
  ASSERT_TRUE(mu);
  StandardViewGeometry g;
  g.size_px = {96, 80};
  g.pixel_mm = {2.0, 2.0};
  for (const double angle : {0.0, 90.0, 33.0, 45.0}) {
    const CarmView v = standard_view("V", angle, g);
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0.1, -0.2, 0.15));
    T.translation() = Eigen::Vector3d(5, -3, 4);
    auto drr = render_drr(*mu, v, T);
    ASSERT_TRUE(drr) << drr.error().message;
    double worst = 0;
    for (int row = 0; row < drr->rows; ++row)
      for (int col = 0; col < drr->columns; ++col) {
        const double expected = 0.02 * chord(T.inverse() * v.source_mm, T.inverse() * pixel_centre(v, col, row), 40.0);
        worst = std::max(worst, std::abs(drr->at(col, row) - expected));
      }
    EXPECT_LT(worst, 1e-5) << "angle " << angle << ": the slabs' lengths add up to the chord";
  }
  // A bone-like rod and a sphere in water: plane by plane against trilinear samples 0.1 mm apart.
  Volume bone = water_box(48, 1.5);
  for (std::size_t k = 0; k < 48; ++k)
    for (std::size_t j = 0; j < 48; ++j)
      for (std::size_t i = 0; i < 48; ++i) {
        const Eigen::Vector3d p = bone.T_lps_ijk() * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if (std::hypot(p.x() - 8, p.y() + 5) < 9 || (p - Eigen::Vector3d(-15, 10, 12)).norm() < 10) bone.voxels[(k * 48 + j) * 48 + i] = 1200.0f;
      }
  auto bone_mu = attenuation(bone);
  ASSERT_TRUE(bone_mu);
  const CarmView v = standard_view("OBL", 30, g);
  auto planes = render_drr(*bone_mu, v, Rigid3::Identity());
  auto fine = render_drr(*bone_mu, v, Rigid3::Identity(), {.step_mm = 0.1, .roi = std::nullopt});
  ASSERT_TRUE(planes && fine);
  double worst = 0, peak = 0;
  for (std::size_t i = 0; i < planes->values.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(planes->values[i] - fine->values[i])));
    peak = std::max(peak, static_cast<double>(fine->values[i]));
  }
  EXPECT_LT(worst, 0.01 * peak) << "worst " << worst << " of " << peak << " (measured 0.42 %: the bone's edges, which bilinear planes blur differently)";
}

TEST(Drr, ACoarserVolumeKeepsTheBoxAndItsLineIntegrals) {
  // 40^3 voxels of 2 mm, 80 mm across: halved and quartered, the box keeps its faces (40 divides
  // by 2 and 4), so every ray's integral stays mu times its chord, up to the plane-by-plane
  // rule's end slabs.
  const Volume box = water_box(40, 2.0);
  const auto mu = attenuation(box);
  ASSERT_TRUE(mu);
  StandardViewGeometry g;
  g.size_px = {64, 64};
  g.pixel_mm = {3.0, 3.0};
  const CarmView v = standard_view("V", 30, g);
  Rigid3 T = Rigid3::Identity();
  T.translation() = Eigen::Vector3d(3, -2, 1);
  const auto fine = render_drr(*mu, v, T);
  ASSERT_TRUE(fine);
  for (const int f : {2, 4}) {
    const AttenuationVolume c = coarser(*mu, f);
    EXPECT_EQ(c.dimensions[0], 40 / f);
    EXPECT_DOUBLE_EQ(c.spacing_mm.x(), 2.0 * f);
    // The same patient point lands on the same place in both grids.
    const Eigen::Vector3d p(7.3, -11.1, 20.4);
    const Eigen::Vector3d i_fine = mu->T_ijk_lps * p, i_coarse = c.T_ijk_lps * p;
    EXPECT_LT((i_coarse - (i_fine - Eigen::Vector3d::Constant(0.5 * (f - 1))) / f).norm(), 1e-12);
    const auto drr = render_drr(c, v, T);
    ASSERT_TRUE(drr);
    double worst = 0, peak = 0;
    for (std::size_t k = 0; k < drr->values.size(); ++k) {
      worst = std::max(worst, static_cast<double>(std::abs(drr->values[k] - fine->values[k])));
      peak = std::max(peak, static_cast<double>(fine->values[k]));
    }
    EXPECT_GT(peak, 1.5);
    EXPECT_LT(worst, 0.05 * peak) << f;  // the box's rim, seen through a coarser grid
  }
  EXPECT_EQ(coarser(*mu, 1).mu, mu->mu);
}

TEST(Drr, AirIsZeroAndAViewThatMissesTheVolumeSeesNothing) {
  Volume air = water_box(16, 2.0);
  std::fill(air.voxels.begin(), air.voxels.end(), -1000.0f);
  auto mu = attenuation(air);
  ASSERT_TRUE(mu);
  const CarmView v = standard_view("AP", 0);
  auto none = render_drr(*mu, v, Rigid3::Identity());
  ASSERT_TRUE(none);
  EXPECT_EQ(*std::max_element(none->values.begin(), none->values.end()), 0.0f);
  auto water = attenuation(water_box(16, 2.0));
  Rigid3 away = Rigid3::Identity();
  away.translation() = Eigen::Vector3d(0, 0, 2000);
  EXPECT_TRUE(view_sees_volume(*water, v, Rigid3::Identity()));
  EXPECT_FALSE(view_sees_volume(*water, v, away));
  auto missed = render_drr(*water, v, away);
  ASSERT_TRUE(missed);
  EXPECT_EQ(*std::max_element(missed->values.begin(), missed->values.end()), 0.0f);
}

TEST(Drr, TheRegionOfInterestAndThePyramid) {
  auto mu = attenuation(water_box(32, 2.0));
  ASSERT_TRUE(mu);
  StandardViewGeometry g;
  g.size_px = {64, 64};
  g.pixel_mm = {2.0, 2.0};
  const CarmView v = standard_view("AP", 0, g);
  auto full = render_drr(*mu, v, Rigid3::Identity());
  auto part = render_drr(*mu, v, Rigid3::Identity(), {.step_mm = 0, .roi = std::array<int, 4>{16, 20, 8, 4}});
  ASSERT_TRUE(full && part);
  for (int row = 0; row < 64; ++row)
    for (int col = 0; col < 64; ++col) {
      const bool inside = col >= 16 && col < 24 && row >= 20 && row < 24;
      EXPECT_EQ(part->at(col, row), inside ? full->at(col, row) : 0.0f) << col << "," << row;
    }
  EXPECT_FALSE(render_drr(*mu, v, Rigid3::Identity(), {.step_mm = 0, .roi = std::array<int, 4>{60, 0, 8, 4}}));
  const CarmView half = downsampled(v, 2);
  EXPECT_EQ(half.size_px[0], 32);
  EXPECT_LT((pixel_centre(half, 0, 0) - pixel_centre(v, 0.5, 0.5)).norm(), 1e-9) << "a coarse pixel's centre is its block's";
  EXPECT_LT((pixel_centre(half, 31, 31) - pixel_centre(v, 62.5, 62.5)).norm(), 1e-9);
  auto coarse = render_drr(*mu, half, Rigid3::Identity());
  ASSERT_TRUE(coarse);
  EXPECT_NEAR(coarse->at(16, 16), 0.25f * (full->at(32, 32) + full->at(33, 32) + full->at(32, 33) + full->at(33, 33)), 0.01);
}

TEST(Drr, BadInputIsNamed) {
  auto mu = attenuation(water_box(8, 1.0));
  ASSERT_TRUE(mu);
  CarmView on = standard_view("AP", 0);
  on.source_mm = on.detector_origin_mm;
  EXPECT_FALSE(render_drr(*mu, on, Rigid3::Identity()));
  Rigid3 nan = Rigid3::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_FALSE(render_drr(*mu, standard_view("AP", 0), nan));
  EXPECT_FALSE(attenuation(Volume{}));
  EXPECT_FALSE(attenuation(water_box(4, 1.0), -1));
}

}  // namespace
}  // namespace ignav::xray
