// SPDX-License-Identifier: BSD-3-Clause
// A known component's radiograph: path lengths through closed meshes against their exact values
// (a box on the central ray, a sphere's chords, two solids on one ray, a hollow tube along its
// axis), no seams where triangles meet, and meshes that are not closed.
#include "ignav/xray/component.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/meshes.hpp"

namespace ignav::xray {
namespace {

Rigid3 at(const Eigen::Vector3d& t, const Eigen::Vector3d& rotation = Eigen::Vector3d::Zero()) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(rotation);
  T.translation() = t;
  return T;
}

StandardViewGeometry small() {
  StandardViewGeometry g;
  g.size_px = {160, 160};
  g.pixel_mm = {0.5, 0.5};
  return g;
}

TEST(Component, BoxOnTheCentralRayIsItsSide) {
  const auto c = make_component(sim::box_mesh(Eigen::Vector3d::Constant(-10), Eigen::Vector3d::Constant(10)), 0.5);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_NEAR(c->volume_mm3, 8000, 1e-6);
  StandardViewGeometry g = small();
  g.size_px = {161, 161};  // pixel 80 on the central ray
  const CarmView ap = standard_view("AP", 0, g);
  const auto r = render_component(*c, ap, Rigid3::Identity());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->at(80, 80), 0.5 * 20, 1e-9);
  // Off-centre rays through the front and back faces: longer by 1/cos of their angle.
  EXPECT_GT(r->at(90, 80), 10.0f);
  EXPECT_LT(r->at(90, 80), 10.0f * 1.01f);
  EXPECT_EQ(r->at(0, 0), 0.0f);
}

TEST(Component, SphereChordsEverywhereWithoutSeams) {
  const double radius = 12;
  const auto c = make_component(sim::sphere_mesh(Eigen::Vector3d::Zero(), radius, 48, 96), 1.0);
  ASSERT_TRUE(c) << c.error().message;
  for (const double angle : {0.0, 37.0, 90.0}) {
    const CarmView v = standard_view("V", angle, small());
    const Rigid3 T = at({1.5, -2, 0.7}, {0.3, -0.2, 0.5});
    const auto r = render_component(*c, v, T);
    ASSERT_TRUE(r) << r.error().message;
    double worst = 0;
    int hit = 0;
    for (int row = 0; row < v.size_px[1]; ++row)
      for (int col = 0; col < v.size_px[0]; ++col) {
        const Eigen::Vector3d q = pixel_centre(v, col, row), s = v.source_mm;
        const Eigen::Vector3d d = (q - s).normalized();
        const Eigen::Vector3d cs = T.translation() - s;
        const double off2 = (cs - cs.dot(d) * d).squaredNorm();
        const double chord = off2 < radius * radius ? 2 * std::sqrt(radius * radius - off2) : 0.0;
        if (std::sqrt(off2) > radius - 1.0) continue;  // the rim, where the polygon and the sphere part
        worst = std::max(worst, std::abs(r->at(col, row) - chord));
        ++hit;
      }
    EXPECT_GT(hit, 1000);
    RecordProperty("worst_mm_" + std::to_string(static_cast<int>(angle)), std::to_string(worst));
    // The inscribed polygon's chord is shorter by at most r (1 - cos(pi / 48)) on each side.
    EXPECT_LT(worst, 2 * radius * (1 - std::cos(std::numbers::pi / 48)) + 0.02) << angle;
  }
}

TEST(Component, TwoSolidsAddAndAHollowTubeIsEmptyAlongItsAxis) {
  const std::array<Mesh, 2> parts{sim::box_mesh({-5, -30, -5}, {5, -20, 5}), sim::box_mesh({-5, 10, -5}, {5, 14, 5})};
  const auto two = make_component(sim::merged(parts), 1.0);
  ASSERT_TRUE(two) << two.error().message;
  StandardViewGeometry g = small();
  g.size_px = {161, 161};
  const CarmView ap = standard_view("AP", 0, g);
  EXPECT_NEAR(render_component(*two, ap, Rigid3::Identity())->at(80, 80), 14.0, 1e-9);

  sim::TubeShape s;
  s.teeth = 4;
  const auto tube = make_component(sim::tube_mesh(s), 1.0);
  ASSERT_TRUE(tube) << tube.error().message;
  const double ring = std::numbers::pi * (9.0 - 2.25) * 100 * std::sin(std::numbers::pi / 48) * 48 / std::numbers::pi;  // the polygon's area
  EXPECT_NEAR(tube->volume_mm3, ring, 0.03 * ring);  // less the teeth's cut
  // Along the tube's axis (the AP ray is along -y: turn the tube's z onto it): nothing inside.
  const auto r = render_component(*tube, ap, at({0, 40, 0}, {std::numbers::pi / 2, 0, 0}));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->at(80, 80), 0.0, 1e-6);
  // 8 pixels off the centre, 2.2 to 2.6 mm off the axis along the tube: in its wall from end to end.
  EXPECT_NEAR(r->at(80 + 8, 80), 100.0, 0.1);
}

TEST(Component, RefusesMeshesThatAreNotClosed) {
  Mesh open = sim::box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  open.triangles.pop_back();
  const auto c = make_component(open);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("not closed"), std::string::npos) << c.error().message;

  Mesh flipped = sim::box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  EXPECT_FALSE(make_component(flipped));
  EXPECT_FALSE(make_component(Mesh{}));
  Mesh nan = sim::box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  nan.points[3].x() = std::nan("");
  EXPECT_FALSE(make_component(nan));
  EXPECT_FALSE(make_component(sim::box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), -1));
  // Inward-facing triangles are turned round.
  Mesh inward = sim::box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  const auto fixed = make_component(inward);
  ASSERT_TRUE(fixed);
  EXPECT_NEAR(fixed->volume_mm3, 1.0, 1e-12);
}

TEST(Component, RefusesAComponentBehindTheSourceAndBadPoses) {
  const auto c = make_component(sim::box_mesh(Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5)));
  ASSERT_TRUE(c);
  const CarmView ap = standard_view("AP", 0, small());
  EXPECT_FALSE(render_component(*c, ap, at(ap.source_mm)));
  Rigid3 nan = Rigid3::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_FALSE(render_component(*c, ap, nan));
  ComponentRenderOptions o;
  o.roi = std::array<int, 4>{100, 100, 100, 100};
  EXPECT_FALSE(render_component(*c, ap, Rigid3::Identity(), o));
}

}  // namespace
}  // namespace ignav::xray
