// SPDX-License-Identifier: BSD-3-Clause
// The spine phantom (its trajectories stay in bone from the lamina to the body, sizes grow down
// the spine), the drill guide's mesh, and the simulated C-arm (exact without noise, Poisson noise
// at its dose, scatter's bias).
#include "ignav/sim/spine_phantom.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_carm.hpp"

namespace ignav::sim {
namespace {

float hu_at(const Volume& v, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ijk = v.T_lps_ijk().inverse() * p;
  const auto i = static_cast<std::size_t>(std::lround(ijk.x())), j = static_cast<std::size_t>(std::lround(ijk.y())),
             k = static_cast<std::size_t>(std::lround(ijk.z()));
  return v.at(i, j, k);
}

TEST(SpinePhantom, EveryTrajectoryRunsInBoneFromTheLaminaIntoTheBody) {
  SpinePhantomOptions o;
  o.spacing_mm = Eigen::Vector3d::Constant(1.0);
  o.noise_hu = 0;
  for (const auto& [first, last] : std::vector<std::pair<int, int>>{{0, 2}, {7, 8}, {14, 16}}) {
    o.first = first;
    o.last = last;
    const auto p = spine_phantom(o);
    ASSERT_TRUE(p) << p.error().message;
    ASSERT_EQ(p->plan.trajectories.size(), static_cast<std::size_t>(last - first + 1));
    for (const auto& t : p->plan.trajectories) {
      const double length = (t.target_lps_mm - t.entry_lps_mm).norm();
      EXPECT_GT(length, 20) << t.label;  // thoracic screws from 25 mm, lumbar to 50
      EXPECT_LT(length, 60) << t.label;
      // Past the first millimetres (the entry sits on the lamina's surface), every sample is bone.
      for (double s = 0.1; s <= 1.0; s += 0.05) {
        const Eigen::Vector3d x = t.entry_lps_mm + s * (t.target_lps_mm - t.entry_lps_mm);
        EXPECT_GT(hu_at(p->ct, x), 150.0f) << t.label << " at " << s;
      }
      // Beyond the entry, outside the bone: soft tissue.
      const Eigen::Vector3d out = t.entry_lps_mm - 8 * (t.target_lps_mm - t.entry_lps_mm).normalized();
      EXPECT_LT(hu_at(p->ct, out), 100.0f) << t.label;
    }
  }
}

TEST(SpinePhantom, AllSeventeenLevelsGrowDownTheSpine) {
  SpinePhantomOptions o;
  o.spacing_mm = Eigen::Vector3d::Constant(4.0);
  o.supersampling = 1;
  const auto p = spine_phantom(o);
  ASSERT_TRUE(p) << p.error().message;
  ASSERT_EQ(p->vertebrae.size(), 17u);
  EXPECT_EQ(p->vertebrae.front().name, "T1");
  EXPECT_EQ(p->vertebrae[11].name, "T12");
  EXPECT_EQ(p->vertebrae.back().name, "L5");
  EXPECT_EQ(p->plan.trajectories[0].label, "T1 left");
  EXPECT_EQ(p->plan.trajectories[1].label, "T2 right");
  for (std::size_t i = 1; i < p->vertebrae.size(); ++i) {
    EXPECT_GT(p->vertebrae[i].height_mm, p->vertebrae[i - 1].height_mm);
    EXPECT_LT(p->vertebrae[i].T_lps_vertebra.translation().z(), p->vertebrae[i - 1].T_lps_vertebra.translation().z());
  }
  const double length = p->vertebrae.front().T_lps_vertebra.translation().z() - p->vertebrae.back().T_lps_vertebra.translation().z();
  EXPECT_NEAR(length, 437, 1);  // an adult's T1 to L5 is about 45 cm
}

TEST(SpinePhantom, RefusesBadOptions) {
  SpinePhantomOptions o;
  o.first = 5;
  o.last = 3;
  EXPECT_FALSE(spine_phantom(o));
  o = {};
  o.last = 17;
  EXPECT_FALSE(spine_phantom(o));
  o = {};
  o.spacing_mm.x() = 0;
  EXPECT_FALSE(spine_phantom(o));
  o = {};
  o.supersampling = 0;
  EXPECT_FALSE(spine_phantom(o));
}

TEST(DrillGuide, IsClosedWithItsTipAtTheOrigin) {
  const Mesh m = drill_guide_mesh();
  const auto c = xray::make_component(m);
  ASSERT_TRUE(c) << c.error().message;
  double z_min = 1e9;
  for (const auto& p : m.points) z_min = std::min(z_min, p.z());
  EXPECT_NEAR(z_min, 0.0, 1e-12);
  // The cannula (the 32-gon's ring, less the teeth) and the handle's two boxes.
  const double ring = 0.5 * 32 * std::sin(2 * std::numbers::pi / 32) * (9.0 - 2.25);
  const double expected = ring * 89.0 + 42 * 15 * 15 + 10 * 17.5 * 15;
  EXPECT_NEAR(c->volume_mm3, expected, 0.02 * expected);
}

CarmView small_view(double angle) {
  StandardViewGeometry g;
  g.size_px = {128, 128};
  g.pixel_mm = {1.2, 1.2};
  return standard_view("V", angle, g);
}

TEST(SimulatedCarm, WithoutNoiseScatterOrBlurItIsTheLineIntegral) {
  const auto guide = xray::make_component(drill_guide_mesh());
  ASSERT_TRUE(guide);
  Rigid3 centred = Rigid3::Identity();
  centred.translation() = Eigen::Vector3d(-20, 0, -50);  // the handle in view
  const PlacedComponent placed{&*guide, centred};
  CarmExposure e;
  e.noise = false;
  e.scatter_fraction = 0;
  e.detector_blur_px = 0;
  const std::array<CarmView, 2> views{small_view(0), small_view(90)};
  const auto shots = simulate_radiographs(nullptr, Rigid3::Identity(), std::span(&placed, 1), views, e);
  ASSERT_TRUE(shots) << shots.error().message;
  ASSERT_EQ(shots->size(), 2u);
  double peak = 0;
  for (const auto& s : *shots)
    for (std::size_t i = 0; i < s.truth.values.size(); ++i) {
      EXPECT_NEAR(s.radiograph.values[i], s.truth.values[i], 1e-5);
      peak = std::max(peak, static_cast<double>(s.truth.values[i]));
    }
  EXPECT_GT(peak, 15 * 0.18);  // the handle, 15 mm of titanium and more
}

TEST(SimulatedCarm, CountingNoiseFallsWithTheSquareRootOfTheDose) {
  const std::array<CarmView, 1> views{small_view(0)};
  std::vector<double> sd;
  for (const double dose : {1e4, 4e4}) {
    CarmExposure e;
    e.photons_per_pixel = dose;
    e.scatter_fraction = 0;
    e.detector_blur_px = 0;
    e.electronic_noise = 0;
    const auto shots = simulate_radiographs(nullptr, Rigid3::Identity(), {}, views, e);
    ASSERT_TRUE(shots);
    double sum = 0, sum2 = 0;
    for (const float v : shots->front().radiograph.values) {
      sum += v;
      sum2 += static_cast<double>(v) * v;
    }
    const double n = static_cast<double>(shots->front().radiograph.values.size());
    sd.push_back(std::sqrt(sum2 / n - (sum / n) * (sum / n)));
    EXPECT_NEAR(sd.back(), 1 / std::sqrt(dose), 0.05 / std::sqrt(dose));  // var(-log(N / I0)) = 1 / I0 for Poisson N
  }
  EXPECT_NEAR(sd[0] / sd[1], 2.0, 0.15);
  // The same seed, the same image.
  CarmExposure e;
  const auto a = simulate_radiographs(nullptr, Rigid3::Identity(), {}, views, e), b = simulate_radiographs(nullptr, Rigid3::Identity(), {}, views, e);
  EXPECT_EQ(a->front().radiograph.values, b->front().radiograph.values);
}

TEST(SimulatedCarm, ScatterLowersTheLineIntegralsBehindTheObject) {
  const auto guide = xray::make_component(drill_guide_mesh());
  const PlacedComponent placed{&*guide, Rigid3::Identity()};
  const std::array<CarmView, 1> views{small_view(0)};
  CarmExposure e;
  e.noise = false;
  e.scatter_fraction = 0.2;
  const auto shots = simulate_radiographs(nullptr, Rigid3::Identity(), std::span(&placed, 1), views, e);
  ASSERT_TRUE(shots);
  const auto& s = shots->front();
  std::size_t darkest = 0;
  for (std::size_t i = 0; i < s.truth.values.size(); ++i)
    if (s.truth.values[i] > s.truth.values[darkest]) darkest = i;
  EXPECT_LT(s.radiograph.values[darkest], 0.9f * s.truth.values[darkest]);
  e.photons_per_pixel = -1;
  EXPECT_FALSE(simulate_radiographs(nullptr, Rigid3::Identity(), {}, views, e));
  const PlacedComponent missing{};
  EXPECT_FALSE(simulate_radiographs(nullptr, Rigid3::Identity(), std::span(&missing, 1), views, {}));
}

}  // namespace
}  // namespace ignav::sim
