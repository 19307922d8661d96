// SPDX-License-Identifier: BSD-3-Clause
// Known-component registration on the simulated C-arm: the spine phantom (L2 to L4) and the drill
// guide standing off a planned pedicle trajectory, three views with counting noise and scatter; the
// patient registered first (with the guide in the images), then the guide from 5 mm and 5 degrees
// off, or from no start at all (located from the residuals' moments); its tip and axis against the
// truth. And bad input.
#include <cmath>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_carm.hpp"
#include "ignav/sim/spine_phantom.hpp"
#include "ignav/xray/component.hpp"

namespace ignav::xray {
namespace {

Rigid3 offset(const Rigid3& T, const Eigen::Vector3d& mm, const Eigen::Vector3d& deg) {
  Rigid3 d = Rigid3::Identity();
  d.linear() = so3_exp(deg * std::numbers::pi / 180);
  d.translation() = mm;
  return d * T;
}

struct Scene {
  sim::SpinePhantom phantom;
  AttenuationVolume mu;
  Component guide;
  std::vector<XrayView> views;
  Rigid3 T_carm_ct, T_carm_guide;
};

Scene make_scene(double pixel_mm) {
  {
    Scene s;
    sim::SpinePhantomOptions o;
    o.first = 13;
    o.last = 15;
    o.spacing_mm = Eigen::Vector3d::Constant(1.5);
    o.supersampling = 1;
    s.phantom = *sim::spine_phantom(o);
    s.mu = *attenuation(s.phantom.ct);
    s.guide = *make_component(sim::drill_guide_mesh());
    // The CT's L3 at the isocentre, turned a little.
    const Eigen::Vector3d l3 = s.phantom.vertebrae[1].T_lps_vertebra.translation();
    s.T_carm_ct = Rigid3::Identity();
    s.T_carm_ct.linear() = so3_exp(Eigen::Vector3d(0.03, -0.02, 0.04));
    s.T_carm_ct.translation() = -(s.T_carm_ct.linear() * l3) + Eigen::Vector3d(2, -1, 3);
    s.T_carm_guide = s.T_carm_ct * sim::drill_guide_on(s.phantom.plan.trajectories[1], 5.0, 0.3);
    StandardViewGeometry g;
    g.size_px = {192, 192};
    g.pixel_mm = {pixel_mm, pixel_mm};
    std::vector<CarmView> views{standard_view("AP", 0, g), standard_view("LAT", 90, g), standard_view("OBL", 40, g)};
    const sim::PlacedComponent placed{&s.guide, s.T_carm_guide};
    auto shots = sim::simulate_radiographs(&s.mu, s.T_carm_ct, std::span(&placed, 1), views, {});
    for (std::size_t i = 0; i < views.size(); ++i) s.views.push_back({views[i], std::move((*shots)[i].radiograph)});
    return s;
  }
}

const Scene& scene() {
  static const Scene s = make_scene(1.6);
  return s;
}

/// The guide whole in every view (1.6 mm pixels cut its handle off in the lateral and oblique views).
const Scene& wide_scene() {
  static const Scene s = make_scene(2.6);
  return s;
}

double tip_error(const Rigid3& a, const Rigid3& b) { return (a.translation() - b.translation()).norm(); }
double axis_error_deg(const Rigid3& a, const Rigid3& b) {
  return std::acos(std::clamp(a.linear().col(2).dot(b.linear().col(2)), -1.0, 1.0)) * 180 / std::numbers::pi;
}

TEST(ComponentRegistration, FindsTheGuideFromFiveMillimetresAndFiveDegrees) {
  const Scene& s = scene();
  // The patient first, with the guide in the images.
  Registration3d2dOptions po;
  po.levels = {4, 2};
  po.search_mm = 8;
  po.search_deg = 4;
  po.evaluations_per_level = 400;
  po.global_restarts = 2;
  const auto patient = register_3d2d(s.mu, s.views, offset(s.T_carm_ct, {3, -2, 2}, {1.5, -1, 1}), po);
  ASSERT_TRUE(patient) << patient.error().message;
  const Rigid3 dp = patient->T_carm_ct.inverse() * s.T_carm_ct;
  RecordProperty("patient_mm", std::to_string(dp.translation().norm()));
  RecordProperty("patient_s", std::to_string(patient->seconds));
  std::vector<Radiograph> backgrounds;
  for (const auto& v : s.views) backgrounds.push_back(*render_drr(s.mu, v.view, patient->T_carm_ct));
  ComponentRegistrationOptions co;
  co.search_mm = 6;
  co.search_deg = 6;
  const auto found = register_component(s.guide, s.views, backgrounds, offset(s.T_carm_guide, {3, -3, 2.5}, {3, -2.5, 3}), co);
  ASSERT_TRUE(found) << found.error().message;
  RecordProperty("guide_tip_mm", std::to_string(tip_error(found->T_carm_component, s.T_carm_guide)));
  RecordProperty("guide_axis_deg", std::to_string(axis_error_deg(found->T_carm_component, s.T_carm_guide)));
  RecordProperty("guide_s", std::to_string(found->seconds));
  EXPECT_LT(tip_error(found->T_carm_component, s.T_carm_guide), 0.5);
  EXPECT_LT(axis_error_deg(found->T_carm_component, s.T_carm_guide), 0.5);
  ASSERT_EQ(found->similarity_per_view.size(), 3u);
}

TEST(ComponentRegistration, LocatesTheGuideWithoutAStart) {
  const Scene& s = wide_scene();
  std::vector<Radiograph> backgrounds;
  for (const auto& v : s.views) backgrounds.push_back(*render_drr(s.mu, v.view, s.T_carm_ct));
  const auto start = locate_component(s.guide, s.views, backgrounds);
  ASSERT_TRUE(start) << start.error().message;
  const Rigid3 d = start->inverse() * s.T_carm_guide;
  RecordProperty("located_mm", std::to_string((start->translation() - s.T_carm_guide.translation()).norm()));
  RecordProperty("located_deg", std::to_string(so3_log(d.linear()).norm() * 180 / std::numbers::pi));
  EXPECT_LT((start->translation() - s.T_carm_guide.translation()).norm(), 40.0);
  EXPECT_LT(so3_log(d.linear()).norm() * 180 / std::numbers::pi, 30.0);
  ComponentRegistrationOptions o;  // the wider search a located start needs
  o.search_mm = 15;
  o.search_deg = 20;
  o.global_restarts = 3;
  const auto found = register_component(s.guide, s.views, backgrounds, *start, o);
  ASSERT_TRUE(found);
  // 2.6 mm pixels (1.6 mm at the isocentre): 0.67 mm and 0.52 degrees.
  EXPECT_LT(tip_error(found->T_carm_component, s.T_carm_guide), 1.0);
  EXPECT_LT(axis_error_deg(found->T_carm_component, s.T_carm_guide), 1.0);
}

TEST(ComponentRegistration, RefusesBadInput) {
  const Scene& s = scene();
  EXPECT_FALSE(register_component(s.guide, {}, {}, s.T_carm_guide));
  const std::vector<Radiograph> one{s.views[0].image};
  EXPECT_FALSE(register_component(s.guide, s.views, one, s.T_carm_guide));  // 1 background for 3 views
  Rigid3 away = s.T_carm_guide;
  away.translation().x() += 2000;
  const auto missed = register_component(s.guide, s.views, {}, away);
  ASSERT_FALSE(missed);
  EXPECT_EQ(missed.error().code, Errc::ill_conditioned);
  std::vector<XrayView> wrong = s.views;
  wrong[0].image.values.pop_back();
  EXPECT_FALSE(register_component(s.guide, wrong, {}, s.T_carm_guide));
  std::vector<XrayView> nans = s.views;
  nans[1].image.values[500] = std::nanf("");
  const auto nan = register_component(s.guide, nans, {}, s.T_carm_guide);
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("NaN"), std::string::npos) << nan.error().message;
  EXPECT_FALSE(locate_component(s.guide, nans, {}));
}

}  // namespace
}  // namespace ignav::xray
