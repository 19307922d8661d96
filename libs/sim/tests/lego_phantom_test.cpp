// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/lego_phantom.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

/// The voxel whose centre is nearest to p (LPS), and that voxel's value.
float sample(const Volume& v, const Eigen::Vector3d& p_lps) {
  const Eigen::Vector3d ijk = v.T_lps_ijk().inverse() * p_lps;
  const auto i = static_cast<std::size_t>(std::lround(ijk.x()));
  const auto j = static_cast<std::size_t>(std::lround(ijk.y()));
  const auto k = static_cast<std::size_t>(std::lround(ijk.z()));
  return v.at(i, j, k);
}

LegoPhantomOptions quiet(PhantomScan scan, double spacing_mm) {
  LegoPhantomOptions o;
  o.scan = scan;
  o.spacing_mm = Eigen::Vector3d::Constant(spacing_mm);
  o.noise_hu = 0.0;
  o.rice_texture_hu = 0.0;
  return o;
}

TEST(LegoGeometry, StudsBricksAndCavities) {
  // Stud (0, 0) on the plate: centre (4, 4), from 3.2 to 4.9 mm.
  EXPECT_TRUE(lego_phantom_contains({4.0, 4.0, 4.8}));
  EXPECT_FALSE(lego_phantom_contains({4.0, 4.0, 5.0}));
  EXPECT_FALSE(lego_phantom_contains({4.0 + 2.5, 4.0, 4.0}));  // just outside the 2.4 mm radius
  EXPECT_TRUE(lego_phantom_contains({4.0 + 2.3, 4.0, 4.0}));
  // Baseplate: 3.2 mm thick, 0.1 mm inside the 128 mm footprint.
  EXPECT_TRUE(lego_phantom_contains({64.0, 64.0, 1.0}));
  EXPECT_FALSE(lego_phantom_contains({0.05, 64.0, 1.0}));
  // Brick C (cells 4..5 x 10..11 on the plate): 1.5 mm walls, hollow, 9.6 mm high, 1.0 mm top.
  EXPECT_TRUE(lego_phantom_contains({32.2, 84.0, 8.0}));    // in the wall (32.1..33.6)
  EXPECT_FALSE(lego_phantom_contains({34.0, 84.0, 8.0}));   // in the cavity
  EXPECT_TRUE(lego_phantom_contains({34.0, 84.0, 12.5}));   // in the top (11.8..12.8)
  EXPECT_TRUE(lego_phantom_contains({40.0, 88.0 + 3.0, 8.0}));   // in the tube wall (2.4..3.255 from (40, 88))
  EXPECT_FALSE(lego_phantom_contains({40.0, 88.0 + 2.0, 8.0}));  // inside the tube
  EXPECT_TRUE(lego_phantom_contains({36.0, 84.0, 14.4}));   // a stud on top of C
  EXPECT_FALSE(lego_phantom_contains({64.0, 64.0, 40.0}));  // above everything
}

TEST(LegoPhantomCt, AlignedScanGeometryAndTruth) {
  LegoPhantomOptions o = quiet(PhantomScan::aligned, 1.0);
  const auto phantom = make_lego_phantom_ct(o);
  ASSERT_TRUE(phantom) << phantom.error().message;
  const Volume& v = phantom->ct;
  EXPECT_EQ(v.dimensions[0], 200u);
  EXPECT_EQ(v.dimensions[1], 200u);
  EXPECT_EQ(v.stored_type, ScalarType::int16);
  EXPECT_LT((v.direction - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Studs point anterior (-y in LPS): the phantom's z axis is -y.
  const Rigid3& T = phantom->truth.T_lps_phantom;
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  ASSERT_EQ(phantom->truth.fiducials.size(), 13u);
  ASSERT_EQ(phantom->truth.targets.size(), 6u);
  const Eigen::Vector3d up_lps = T.linear() * Eigen::Vector3d::UnitZ();
  for (const TruthPoint& f : phantom->truth.fiducials) {
    // A stud top: ABS just below it, air just above.
    const Eigen::Vector3d p_phantom = T.inverse() * f.p_lps_mm;
    EXPECT_TRUE(lego_phantom_contains(p_phantom - 0.3 * Eigen::Vector3d::UnitZ())) << f.label;
    EXPECT_FALSE(lego_phantom_contains(p_phantom + 0.3 * Eigen::Vector3d::UnitZ())) << f.label;
    EXPECT_NEAR(sample(v, f.p_lps_mm - 1.0 * up_lps), o.abs_hu, 1.0) << f.label << " " << f.description;
    EXPECT_NEAR(sample(v, f.p_lps_mm + 2.0 * up_lps), o.air_hu, 1.0) << f.label;
  }
  // Cavity targets are air, the baseplate target is ABS.
  for (std::size_t t = 0; t < 5; ++t) EXPECT_NEAR(sample(v, phantom->truth.targets[t].p_lps_mm), o.air_hu, 1.0);
  EXPECT_NEAR(sample(v, phantom->truth.targets[5].p_lps_mm), o.abs_hu, 1.0);
  // Outside the 200 mm reconstruction circle, as a real scanner writes it.
  EXPECT_EQ(v.at(0, 0, 0), -3024.0f);
}

TEST(LegoPhantomCt, PartialVolumeAtTheBaseplateSurface) {
  LegoPhantomOptions o = quiet(PhantomScan::aligned, 1.0);
  o.supersampling = 4;
  const auto phantom = make_lego_phantom_ct(o);
  ASSERT_TRUE(phantom);
  const Volume& v = phantom->ct;
  const Rigid3& T = phantom->truth.T_lps_phantom;
  // Between four studs the plate's top face (phantom z = 3.2) is a plane y = const in LPS.
  const Eigen::Vector3d surface = T * Eigen::Vector3d(8.0, 8.0, 3.2);
  const Eigen::Vector3d ijk = v.T_lps_ijk().inverse() * surface;
  const auto i = static_cast<std::size_t>(std::lround(ijk.x()));
  const auto k = static_cast<std::size_t>(std::lround(ijk.z()));
  const auto j = static_cast<std::size_t>(std::lround(ijk.y()));
  // The voxel j spans y_c +- 0.5; the plate is at y > surface.y (posterior).
  const double y_c = (v.T_lps_ijk() * Eigen::Vector3d(double(i), double(j), double(k))).y();
  const double inside = std::clamp(y_c + 0.5 - surface.y(), 0.0, 1.0);
  const double expected = inside * o.abs_hu + (1 - inside) * o.air_hu;
  // 4 samples across the surface: the fraction is quantised to 1/4, off by at most 1/8 of 1250 HU.
  EXPECT_NEAR(v.at(i, j, k), expected, 1250.0 / 8.0 + 1.0) << "inside fraction " << inside;
  EXPECT_GT(inside, 0.05);
  EXPECT_LT(inside, 0.95);
}

TEST(LegoPhantomCt, AngledScanIsTiltedAboutTwoAxes) {
  const auto phantom = make_lego_phantom_ct(quiet(PhantomScan::angled, 1.5));
  ASSERT_TRUE(phantom) << phantom.error().message;
  const Rigid3& T = phantom->truth.T_lps_phantom;
  // cos(angle between the stud axis and anterior) = cos(20) cos(20) for tilts about x then y.
  const double c = (T.linear() * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d(0, -1, 0));
  EXPECT_NEAR(std::acos(c), std::acos(std::pow(std::cos(20.0 * std::numbers::pi / 180), 2)), 1e-9);
  for (const TruthPoint& t : phantom->truth.targets) {
    EXPECT_TRUE(std::isfinite(sample(phantom->ct, t.p_lps_mm)));
  }
  EXPECT_NEAR(sample(phantom->ct, phantom->truth.targets[0].p_lps_mm), -1000.0, 1.0);
}

TEST(LegoPhantomCt, RiceBuriesTheFirstLayerButNotItsCavities) {
  LegoPhantomOptions o = quiet(PhantomScan::rice, 1.0);
  const auto phantom = make_lego_phantom_ct(o);
  ASSERT_TRUE(phantom) << phantom.error().message;
  const Rigid3& T = phantom->truth.T_lps_phantom;
  // Only studs above the rice can be touched: those on the upper bricks.
  EXPECT_EQ(phantom->truth.fiducials.size(), 5u);
  // Rice beside brick C, at mid height; air in C's closed cavity; air above the rice.
  EXPECT_NEAR(sample(phantom->ct, T * Eigen::Vector3d(20.0, 84.0, 8.0)), o.rice_hu, 1.0);
  EXPECT_NEAR(sample(phantom->ct, phantom->truth.targets[2].p_lps_mm), o.air_hu, 1.0);
  EXPECT_NEAR(sample(phantom->ct, T * Eigen::Vector3d(20.0, 84.0, 30.0)), o.air_hu, 1.0);
  EXPECT_NEAR(sample(phantom->ct, T * Eigen::Vector3d(-7.0, 64.0, 8.0)), o.container_hu, 1.0);  // box wall
}

TEST(LegoPhantomCt, NoiseHasTheRequestedSigmaAndIsSeeded) {
  LegoPhantomOptions o = quiet(PhantomScan::aligned, 2.0);
  o.noise_hu = 20.0;
  const auto a = make_lego_phantom_ct(o);
  const auto b = make_lego_phantom_ct(o);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->ct.voxels, b->ct.voxels);
  // Air in front of the phantom (anterior, y < 0) inside the field of view.
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t k = 0; k < a->ct.dimensions[2]; ++k) {
    for (std::size_t i = 40; i < 60; ++i) {
      const double x = a->ct.at(i, 20, k) - o.air_hu;
      sum += x;
      sum2 += x * x;
      ++n;
    }
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 3.0);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), 20.0, 2.0);
  o.seed = 2;
  const auto c = make_lego_phantom_ct(o);
  ASSERT_TRUE(c);
  EXPECT_NE(a->ct.voxels, c->ct.voxels);
}

TEST(LegoPhantomCt, ReportsProgressAndRefusesBadOptions) {
  LegoPhantomOptions o = quiet(PhantomScan::aligned, 3.0);
  double last = -1;
  bool monotonic = true;
  o.progress = [&](double f) {
    monotonic &= f >= last;
    last = f;
  };
  ASSERT_TRUE(make_lego_phantom_ct(o));
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(last, 1.0);

  LegoPhantomOptions bad = quiet(PhantomScan::aligned, 1.0);
  bad.spacing_mm.z() = 0;
  EXPECT_EQ(make_lego_phantom_ct(bad).error().code, Errc::invalid_argument);
  bad = quiet(PhantomScan::aligned, 1.0);
  bad.supersampling = 0;
  EXPECT_EQ(make_lego_phantom_ct(bad).error().code, Errc::invalid_argument);
  bad = quiet(PhantomScan::aligned, 1.0);
  bad.field_of_view_mm = 100;
  const auto small = make_lego_phantom_ct(bad);
  ASSERT_FALSE(small);
  EXPECT_NE(small.error().message.find("field of view"), std::string::npos);
  bad = quiet(PhantomScan::aligned, 1.0);
  bad.noise_hu = std::nan("");
  EXPECT_FALSE(make_lego_phantom_ct(bad));
}

}  // namespace
}  // namespace ignav::sim
