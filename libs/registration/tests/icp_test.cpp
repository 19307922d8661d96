// SPDX-License-Identifier: BSD-3-Clause
// ICP on the real liver surface (SciKit-Surgery's model): a traced patch, displaced by a known
// transform, with seeded noise and stray points.
#include "ignav/registration/icp.hpp"

#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"

namespace ignav::registration {
namespace {

const std::filesystem::path kLiver = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Liver_liver.vtk";

struct Scene {
  Mesh mesh;
  SurfaceModel model;
  std::vector<Eigen::Vector3d> patch;  ///< model-space points of a traced region (about a third)
};

const Scene& liver() {
  static const Scene scene = [] {
    auto mesh = io::read_mesh(kLiver);
    EXPECT_TRUE(mesh) << mesh.error().message;
    auto model = SurfaceModel::from_mesh(*mesh, 1.0);
    EXPECT_TRUE(model) << model.error().message;
    // The anterior third: vertices on the side of +y of the centroid, thinned to 2 mm like a tracing.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : mesh->points) c += p / static_cast<double>(mesh->points.size());
    std::vector<Eigen::Vector3d> side;
    for (const auto& p : mesh->points) {
      if (p.y() > c.y() + 20) side.push_back(p);
    }
    auto patch = downsample(side, 2.0);
    EXPECT_TRUE(patch);
    return Scene{*mesh, *model, *patch};
  }();
  return scene;
}

Rigid3 displacement(double deg, double mm) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(1, -2, 1.5).normalized() * deg * std::numbers::pi / 180);
  T.translation() = Eigen::Vector3d(1, 1, -1).normalized() * mm;
  return T;
}

/// TRE over every model vertex: how far the estimate puts each point of the organ.
double tre_rms(const Rigid3& T_est, const Rigid3& T_true, const Mesh& mesh) {
  double sq = 0;
  for (const auto& p : mesh.points) sq += (T_est * p - T_true * p).squaredNorm();
  return std::sqrt(sq / static_cast<double>(mesh.points.size()));
}

TEST(Icp, RecoversATracedPatchFromNearby) {
  const Scene& s = liver();
  ASSERT_GT(s.patch.size(), 100u);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Rigid3 T_points_model = displacement(6, 8);  // where the tracker sees the organ
  std::vector<Eigen::Vector3d> traced;
  for (const auto& p : s.patch) traced.push_back(T_points_model * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  for (IcpMetric metric : {IcpMetric::point_to_plane, IcpMetric::point_to_point}) {
    IcpOptions o;
    o.metric = metric;
    o.max_iterations = 200;
    const auto r = icp(s.model, traced, o);
    ASSERT_TRUE(r) << r.error().message;
    const Rigid3 T_true = T_points_model.inverse();
    EXPECT_LT(tre_rms(r->T_model_points, T_true, s.mesh), 1.0) << static_cast<int>(metric);
    EXPECT_TRUE(r->converged);
    EXPECT_LT(r->rms_mm, 0.6);
    EXPECT_DOUBLE_EQ(r->inlier_fraction, 1.0);
    EXPECT_GT(r->rms_history_mm.front(), r->rms_history_mm.back());
  }
}

TEST(Icp, TrimmingIgnoresStrayPoints) {
  const Scene& s = liver();
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_real_distribution<double> stray(8.0, 15.0);
  const Rigid3 T_points_model = displacement(4, 5);
  std::vector<Eigen::Vector3d> traced;
  for (std::size_t i = 0; i < s.patch.size(); ++i) {
    Eigen::Vector3d p = T_points_model * s.patch[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (i % 10 == 0) p += Eigen::Vector3d(0, stray(rng), 0);  // the pointer lifted off the surface
    traced.push_back(p);
  }
  IcpOptions plain;
  const auto untrimmed = icp(s.model, traced, plain);
  IcpOptions trimmed;
  trimmed.trim_fraction = 0.85;
  const auto r = icp(s.model, traced, trimmed);
  ASSERT_TRUE(untrimmed && r);
  const Rigid3 T_true = T_points_model.inverse();
  EXPECT_LT(tre_rms(r->T_model_points, T_true, s.mesh), 1.0);
  EXPECT_LT(tre_rms(r->T_model_points, T_true, s.mesh), tre_rms(untrimmed->T_model_points, T_true, s.mesh));
  EXPECT_NEAR(r->inlier_fraction, 0.85, 0.01);
}

TEST(Icp, DegenerateAndBadInput) {
  // A flat square: sliding along it is free, so point-to-plane ICP must refuse.
  Mesh plane;
  plane.points = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  plane.triangles = {{0, 1, 2}, {0, 2, 3}};
  auto model = SurfaceModel::from_mesh(plane, 2.0);
  ASSERT_TRUE(model);
  EXPECT_NEAR(model->surface_area_mm2(), 10000.0, 1e-6);
  std::vector<Eigen::Vector3d> flat;
  for (int i = 0; i < 50; ++i) flat.emplace_back(10 + i, 20 + (i * 7) % 50, 0.5);
  const auto r = icp(*model, flat);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::ill_conditioned);
  EXPECT_FALSE(icp(*model, std::span(flat).first(3)));
  flat[4].x() = std::nan("");
  EXPECT_NE(icp(*model, flat).error().message.find("point 4"), std::string::npos);
  EXPECT_FALSE(SurfaceModel::from_mesh(Mesh{}, 1.0));
  IcpOptions bad;
  bad.trim_fraction = 0.1;
  EXPECT_FALSE(icp(*model, std::span(flat).first(3), bad));
}

TEST(Downsample, NoTwoKeptPointsAreCloserThanTheSpacing) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 30.0);
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 3000; ++i) cloud.emplace_back(u(rng), u(rng), u(rng) / 10);
  const auto kept = downsample(cloud, 2.0);
  ASSERT_TRUE(kept);
  EXPECT_LT(kept->size(), cloud.size());
  for (std::size_t i = 0; i < kept->size(); ++i) {
    for (std::size_t j = i + 1; j < kept->size(); ++j) ASSERT_GE(((*kept)[i] - (*kept)[j]).norm(), 2.0);
  }
  // Every input point has a kept point within the spacing (nothing is left uncovered).
  for (const auto& p : cloud) {
    double best = 1e9;
    for (const auto& k : *kept) best = std::min(best, (k - p).norm());
    ASSERT_LT(best, 2.0);
  }
  EXPECT_FALSE(downsample(cloud, 0.0));
}

}  // namespace
}  // namespace ignav::registration

namespace ignav::registration {
namespace {

TEST(FarthestPointSample, SpreadsTheSamplesAndKeepsSmallSets) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 100);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  const auto closest_pair = [](const std::vector<Eigen::Vector3d>& s) {
    double best = 1e9;
    for (std::size_t i = 0; i < s.size(); ++i) {
      for (std::size_t j = i + 1; j < s.size(); ++j) best = std::min(best, (s[i] - s[j]).norm());
    }
    return best;
  };
  const auto sample = farthest_point_sample(points, 20);
  ASSERT_EQ(sample.size(), 20u);
  EXPECT_EQ(sample.front(), points.front());
  // Twenty points spread through a 100 mm cube stand far apart; the first twenty drawn do not.
  EXPECT_GT(closest_pair(sample), 25.0);
  EXPECT_GT(closest_pair(sample), 2 * closest_pair({points.begin(), points.begin() + 20}));
  EXPECT_EQ(farthest_point_sample(std::span(points).first(5), 20).size(), 5u);
}

}  // namespace
}  // namespace ignav::registration
