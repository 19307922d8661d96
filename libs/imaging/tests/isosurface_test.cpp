// SPDX-License-Identifier: BSD-3-Clause
// The isosurface of a ball of known radius on oblique, anisotropic and left-handed grids, with and
// without block averaging; the real LEGO CT; bad input.
#include "ignav/imaging/isosurface.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "ignav/io/volume_io.hpp"

namespace ignav::imaging {
namespace {

constexpr double kRadius = 20.0;

/// A ball of plastic (1000) in air (-1000), smooth over a voxel at its edge, centred at `centre`.
Volume ball(const Eigen::Matrix3d& direction, const Eigen::Vector3d& spacing, const Eigen::Vector3d& centre) {
  Volume v;
  v.dimensions = {64, 56, 48};
  v.spacing_mm = spacing;
  v.direction = direction;
  const Eigen::Vector3d half = direction * (spacing.array() * Eigen::Array3d(63, 55, 47)).matrix() / 2;
  v.origin_lps_mm = centre - half;
  v.voxels.resize(v.voxel_count());
  const Affine3 T = v.T_lps_ijk();
  for (std::size_t k = 0; k < v.dimensions[2]; ++k)
    for (std::size_t j = 0; j < v.dimensions[1]; ++j)
      for (std::size_t i = 0; i < v.dimensions[0]; ++i) {
        const double r = (T * Eigen::Vector3d(i, j, k) - centre).norm();
        v.voxels[v.index(i, j, k)] = static_cast<float>(-1000.0 * std::tanh((r - kRadius) / 1.0));
      }
  return v;
}

/// The CT's value at a point (trilinear; NaN outside the grid).
double value_at(const Volume& v, const Eigen::Vector3d& p_lps) {
  const Eigen::Vector3d ijk = v.T_lps_ijk().inverse() * p_lps;
  const Eigen::Vector3d lo = ijk.array().floor();
  for (int a = 0; a < 3; ++a) {
    if (lo[a] < 0 || lo[a] + 1 >= static_cast<double>(v.dimensions[a])) return NAN;
  }
  const Eigen::Vector3d f = ijk - lo;
  double sum = 0;
  for (int c = 0; c < 8; ++c) {
    const std::size_t i = static_cast<std::size_t>(lo.x()) + (c & 1), j = static_cast<std::size_t>(lo.y()) + ((c >> 1) & 1),
                      k = static_cast<std::size_t>(lo.z()) + ((c >> 2) & 1);
    const double w = ((c & 1) ? f.x() : 1 - f.x()) * ((c & 2) ? f.y() : 1 - f.y()) * ((c & 4) ? f.z() : 1 - f.z());
    sum += w * v.voxels[v.index(i, j, k)];
  }
  return sum;
}

/// Of every 20th triangle, the fraction whose centre has the volume above `threshold` a step
/// inward (against its normal, from the winding) and below it a step outward.
double fraction_straddling(const Volume& v, const Mesh& mesh, double threshold, double step_mm) {
  int straddles = 0, checked = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); t += 20) {
    const auto& [a, b, c] = mesh.triangles[t];
    const Eigen::Vector3d n = (mesh.points[b] - mesh.points[a]).cross(mesh.points[c] - mesh.points[a]).normalized();
    const Eigen::Vector3d centre = (mesh.points[a] + mesh.points[b] + mesh.points[c]) / 3;
    const double inside = value_at(v, centre - step_mm * n), outside = value_at(v, centre + step_mm * n);
    if (std::isnan(inside) || std::isnan(outside)) continue;
    ++checked;
    straddles += inside > threshold && outside < threshold;
  }
  return checked > 0 ? static_cast<double>(straddles) / checked : 0.0;
}

void expect_ball(const Isosurface& s, const Eigen::Vector3d& centre, double tolerance_mm) {
  ASSERT_GT(s.mesh.triangles.size(), 500u);
  double worst = 0;
  for (const auto& p : s.mesh.points) worst = std::max(worst, std::abs((p - centre).norm() - kRadius));
  EXPECT_LT(worst, tolerance_mm);
  EXPECT_NEAR(s.area_mm2, 4 * std::numbers::pi * kRadius * kRadius, 0.03 * 4 * std::numbers::pi * kRadius * kRadius);
  // Wound outward: the enclosed volume comes out positive.
  EXPECT_NEAR(signed_volume_mm3(s.mesh), 4.0 / 3 * std::numbers::pi * std::pow(kRadius, 3), 0.04 * 4.0 / 3 * std::numbers::pi * std::pow(kRadius, 3));
}

TEST(Isosurface, BallOnObliqueAnisotropicGrids) {
  const Eigen::Vector3d centre(12, -30, 55);
  const Eigen::Matrix3d oblique = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (const Eigen::Matrix3d& direction : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), oblique,
                                           Eigen::Matrix3d(oblique * Eigen::Vector3d(1, 1, -1).asDiagonal())}) {
    SCOPED_TRACE(direction.determinant() < 0 ? "left-handed" : "right-handed");
    auto s = isosurface(ball(direction, Eigen::Vector3d(0.8, 0.9, 1.2), centre), {.threshold = 0.0, .max_voxels = 0});
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->block_in_plane, 1);
    expect_ball(*s, centre, 0.15);
  }
}

TEST(Isosurface, BlockAveragingKeepsTheSurfaceInPlace) {
  const Eigen::Vector3d centre(0, 0, 0);
  const Volume v = ball(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.9, 0.9, 1.0), centre);
  auto s = isosurface(v, {.threshold = 0.0, .max_voxels = v.voxel_count() / 5});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_GE(s->block_in_plane, 2);
  EXPECT_LE(static_cast<std::size_t>((64 + s->block_in_plane - 1) / s->block_in_plane) * ((56 + s->block_in_plane - 1) / s->block_in_plane) *
                ((48 + s->block_through - 1) / s->block_through),
            v.voxel_count() / 5);
  expect_ball(*s, centre, 0.5);
}

TEST(Isosurface, TheLegoCtAtPlasticAndAtAir) {
  auto ct = io::read_volume(std::filesystem::path(IGNAV_TEST_DATA_DIR) / "lego_phantom_ct");
  ASSERT_TRUE(ct) << ct.error().message;
  auto plastic = isosurface(*ct, {.threshold = -300.0});
  ASSERT_TRUE(plastic) << plastic.error().message;
  EXPECT_EQ(plastic->block_in_plane, 2) << "512 x 512 x 108 voxels averaged to at most 8 million";
  std::printf("LEGO CT at -300 HU: %zu triangles, %.0f cm^2\n", plastic->mesh.triangles.size(), plastic->area_mm2 / 100);
  EXPECT_GT(plastic->mesh.triangles.size(), 10000u);
  // It lies at the threshold, wound outward: 0.3 mm either side of a triangle the full-resolution
  // CT is above -300 HU inside and below it outside for 81 % of the triangles (the rest are on the
  // CT's noise and the 2x averaging; wound the other way, none would be). The area is golden:
  // 3914 cm^2 here.
  EXPECT_GT(fraction_straddling(*ct, plastic->mesh, -300.0, 0.3), 0.7);
  EXPECT_NEAR(plastic->area_mm2 / 100, 3914, 0.03 * 3914);
  // Every vertex lies inside the CT's field.
  const Affine3 T = ct->T_lps_ijk();
  const Affine3 inv = T.inverse();
  for (std::size_t i = 0; i < plastic->mesh.points.size(); i += 97) {
    const Eigen::Vector3d ijk = inv * plastic->mesh.points[i];
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(ijk[a], -1.0);
      EXPECT_LE(ijk[a], static_cast<double>(ct->dimensions[a]));
    }
  }
  // Nothing at all above the CT's maximum.
  EXPECT_FALSE(isosurface(*ct, {.threshold = 1e6}));
}

TEST(Isosurface, BadInput) {
  Volume empty;
  EXPECT_EQ(isosurface(empty).error().code, Errc::invalid_argument);
  Volume v = ball(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero());
  v.voxels.pop_back();
  EXPECT_NE(isosurface(v).error().message.find("dimensions"), std::string::npos);
  v = ball(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero());
  EXPECT_EQ(isosurface(v, {.threshold = NAN}).error().code, Errc::invalid_argument);
  const auto none = isosurface(v, {.threshold = 5000.0});
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::not_found);
  EXPECT_NE(none.error().message.find("5000"), std::string::npos) << none.error().message;
}

}  // namespace
}  // namespace ignav::imaging
