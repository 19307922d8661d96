// SPDX-License-Identifier: BSD-3-Clause
// 3D-2D registration on a synthetic spine (vertebral bodies, posterior elements, in soft tissue):
// radiographs are its DRRs at a known pose with noise; the registration starts 8 mm and 4 degrees
// away and must come back, with every metric; and bad input. Sized by a sweep of 24 random
// directions of that offset and CMA-ES seeds with the defaults (GC globally, then GO): every one
// within 0.04 mm and 0.11 degrees, about 2.5 s each. Without the global stage's restarts 4 of 8
// ended 4 to 14 degrees off (a vertebra's near-symmetry about the spine's axis).
#include "ignav/xray/registration.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::xray {
namespace {

Volume spine(std::size_t n = 72, double spacing = 2.0) {
  Volume v;
  v.dimensions = {n, n, n};
  v.spacing_mm = Eigen::Vector3d::Constant(spacing);
  v.origin_lps_mm = Eigen::Vector3d::Constant(-0.5 * static_cast<double>(n - 1) * spacing);
  v.voxels.assign(n * n * n, -1000.0f);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d p = v.T_lps_ijk() * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        float hu = std::hypot(p.x() / 65, p.y() / 50) < 1 ? 30.0f : -1000.0f;
        const double level = std::fmod(p.z() + 300, 28.0);  // a vertebra every 28 mm, a disc between
        const bool body = std::hypot(p.x(), p.y() + 5) < 17 && level > 4;
        if (body) hu = std::hypot(p.x(), p.y() + 5) > 14 ? 900.0f : 300.0f;  // cortical shell, cancellous inside
        if (level > 8 && level < 20 && std::abs(std::abs(p.x()) - 10) < 3 && p.y() > 10 && p.y() < 28) hu = 800.0f;  // pedicles
        if (level > 6 && level < 22 && std::abs(p.x()) < 3 && p.y() > 28 && p.y() < 45) hu = 800.0f;  // spinous process
        v.voxels[(k * n + j) * n + i] = hu;
      }
  return v;
}

struct Scene {
  AttenuationVolume mu;
  std::vector<XrayView> views;
  Rigid3 truth = Rigid3::Identity();
};

Scene scene(double noise = 0.01) {
  Scene s;
  s.mu = *attenuation(spine());
  s.truth.linear() = so3_exp(Eigen::Vector3d(0.03, -0.02, 0.05));
  s.truth.translation() = Eigen::Vector3d(3, -2, 5);
  StandardViewGeometry g;
  g.size_px = {128, 128};
  g.pixel_mm = {2.4, 2.4};
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, noise);
  for (const auto& [name, angle] : std::vector<std::pair<std::string, double>>{{"AP", 0}, {"LAT", 90}}) {
    XrayView v{standard_view(name, angle, g), *render_drr(s.mu, standard_view(name, angle, g), s.truth)};
    for (auto& x : v.image.values) x += static_cast<float>(n(rng));
    s.views.push_back(std::move(v));
  }
  return s;
}

Rigid3 offset(const Rigid3& T, const Eigen::Vector3d& mm, const Eigen::Vector3d& deg) {
  Rigid3 d = Rigid3::Identity();
  d.linear() = so3_exp(deg * std::numbers::pi / 180);
  d.translation() = mm;
  return d * T;
}

TEST(Register3d2d, ComesBackFromEightMillimetresAndFourDegreesWithEveryMetric) {
  const Scene s = scene();
  const Rigid3 start = offset(s.truth, {6, -4, 3}, {2.5, -2, 2});
  for (const Metric m : {Metric::gradient_orientation, Metric::gradient_correlation, Metric::ncc}) {
    Registration3d2dOptions o;
    o.metric = m;
    o.levels = {4, 2, 1};
    o.search_mm = 10;
    o.search_deg = 5;
    std::vector<int> levels;
    o.progress = [&](const xray::SearchProgress& p) {
      if (p.level_done()) levels.push_back(p.factor);
    };
    auto r = register_3d2d(s.mu, s.views, start, o);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(levels, (std::vector<int>{4, 2, 1}));
    const double mm = translation_distance_mm(r->T_carm_ct, s.truth), deg = rotation_angle_rad(r->T_carm_ct, s.truth) * 180 / std::numbers::pi;
    EXPECT_LT(mm, 0.5) << to_string(m) << ": " << mm << " mm, " << deg << " deg, " << r->evaluations << " evaluations, " << r->seconds << " s";
    EXPECT_LT(deg, 0.3) << to_string(m);
    EXPECT_EQ(r->similarity_per_view.size(), 2u);
  }
}

TEST(Register3d2d, DefaultPyramidFollowsTheViewsSizeAndItsGlobalStageRuns) {
  const auto views_of = [](int side) {
    StandardViewGeometry g;
    g.size_px = {side, side};
    return std::vector<XrayView>{{standard_view("AP", 0, g), {}}};
  };
  EXPECT_EQ(default_levels(views_of(96)), (std::vector<int>{1}));
  EXPECT_EQ(default_levels(views_of(128)), (std::vector<int>{2, 1}));
  EXPECT_EQ(default_levels(views_of(256)), (std::vector<int>{4, 2}));
  EXPECT_EQ(default_levels(views_of(512)), (std::vector<int>{8, 4}));
  EXPECT_EQ(default_levels(views_of(1024)), (std::vector<int>{16, 8}));
  // With the default (empty) levels every stage renders: the global stage's best is a similarity,
  // not the -infinity of DRRs that were never made.
  const Scene s = scene();
  Registration3d2dOptions o;
  std::vector<double> best;
  std::vector<xray::SearchProgress> reports;
  o.progress = [&](const xray::SearchProgress& p) {
    reports.push_back(p);
    if (p.level_done()) best.push_back(p.similarity);
  };
  const auto r = register_3d2d(s.mu, s.views, offset(s.truth, {2, -1, 1}, {1, 0, -1}), o);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(best.size(), 2u);
  for (const double b : best) EXPECT_TRUE(std::isfinite(b) && b > 0.3) << b;
  // Every run reports (the global stage's restarts too), evaluations never go back, and the last
  // report's pose is the result.
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(o.global_restarts + 1));
  for (std::size_t i = 1; i < reports.size(); ++i) EXPECT_GE(reports[i].evaluations, reports[i - 1].evaluations);
  EXPECT_EQ(reports.back().evaluations, r->evaluations);
  EXPECT_TRUE(reports.back().pose.isApprox(r->T_carm_ct, 1e-9));
}

TEST(Register3d2d, BadInputIsNamed) {
  const Scene s = scene();
  EXPECT_FALSE(register_3d2d(s.mu, {}, s.truth));
  auto wrong = s.views;
  wrong[1].image = downsample_image(wrong[1].image, 2);
  const auto sizes = register_3d2d(s.mu, wrong, s.truth);
  ASSERT_FALSE(sizes);
  EXPECT_NE(sizes.error().message.find("LAT"), std::string::npos) << sizes.error().message;
  const auto away = register_3d2d(s.mu, s.views, offset(s.truth, {0, 0, 3000}, {0, 0, 0}));
  ASSERT_FALSE(away);
  EXPECT_EQ(away.error().code, Errc::ill_conditioned);
  Registration3d2dOptions zero;
  zero.levels = {0};
  EXPECT_FALSE(register_3d2d(s.mu, s.views, s.truth, zero));
  // An image of NaNs (a detector's dead frame, a failed conversion) is named, not registered to.
  auto nans = s.views;
  std::fill(nans[0].image.values.begin(), nans[0].image.values.end(), std::nanf(""));
  const auto nan = register_3d2d(s.mu, nans, s.truth);
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("'AP'"), std::string::npos) << nan.error().message;
  EXPECT_NE(nan.error().message.find("NaN"), std::string::npos) << nan.error().message;
  Registration3d2dOptions centre;
  centre.rotation_centre_lps_mm = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_FALSE(register_3d2d(s.mu, s.views, s.truth, centre));
}

}  // namespace
}  // namespace ignav::xray
