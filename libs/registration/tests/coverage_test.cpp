// SPDX-License-Identifier: BSD-3-Clause
// The tracing coverage check on the real kidney surface: tracings of known extent, the area
// reconstructed by ball pivoting against the area of the model triangles they cover.
#include "ignav/registration/coverage.hpp"

#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "ignav/io/mesh_io.hpp"
#include "ignav/registration/icp.hpp"

namespace ignav::registration {
namespace {

const std::filesystem::path kKidney = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk";

double area(const Mesh& m, const std::function<bool(const Eigen::Vector3d&)>& inside) {
  double a = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d &p = m.points[t[0]], &q = m.points[t[1]], &r = m.points[t[2]];
    if (!inside || (inside(p) && inside(q) && inside(r))) a += 0.5 * (q - p).cross(r - p).norm();
  }
  return a;
}

TEST(Coverage, ReconstructedAreaFollowsTheTracedExtent) {
  auto mesh = io::read_mesh(kKidney);
  ASSERT_TRUE(mesh) << mesh.error().message;
  const double total = area(*mesh, nullptr);
  Eigen::Vector3d lo = mesh->points[0], hi = mesh->points[0];
  for (const auto& p : mesh->points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 0.3);
  // Tracings over the lower 4, 15 and 40 % of the kidney (in y), thinned to 3 mm, 0.3 mm of noise.
  for (double share : {0.04, 0.15, 0.4}) {
    const auto inside = [&](const Eigen::Vector3d& p) { return p.y() < lo.y() + share * (hi.y() - lo.y()); };
    std::vector<Eigen::Vector3d> side;
    for (const auto& p : mesh->points) {
      if (inside(p)) side.push_back(p + Eigen::Vector3d(g(rng), g(rng), g(rng)));
    }
    auto traced = downsample(side, 3.0);
    ASSERT_TRUE(traced);
    const double truth = area(*mesh, inside) / total;
    const auto c = tracing_coverage(*traced, total);
    ASSERT_TRUE(c) << c.error().message;
    std::printf("share %.2f: %zu points, spacing %.2f mm, covered %.3f (true %.3f), %zu triangles\n", share, traced->size(), c->spacing_mm,
                c->fraction, truth, c->triangles);
    // One-sided, as the gate needs: overstating the coverage lets a too-small tracing through, so
    // at most 3 % over the truth; understating it only asks for more tracing, so 10 % under is
    // allowed. Seeds 1-8 gave 0.95-1.00 (4 %), 0.96-0.99 (15 %), 0.94-0.96 (40 %) of the truth.
    EXPECT_LE(c->fraction, 1.03 * truth) << share;
    EXPECT_GE(c->fraction, 0.90 * truth) << share;
  }
}

TEST(Coverage, BadInput) {
  std::vector<Eigen::Vector3d> few(9, Eigen::Vector3d::Zero());
  EXPECT_EQ(tracing_coverage(few, 100).error().code, Errc::invalid_argument);
  std::vector<Eigen::Vector3d> same(20, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(tracing_coverage(same, 100).error().code, Errc::ill_conditioned);
  std::vector<Eigen::Vector3d> grid;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) grid.emplace_back(2.0 * i, 2.0 * j, 0);
  }
  EXPECT_EQ(tracing_coverage(grid, 0).error().code, Errc::invalid_argument);
  EXPECT_EQ(tracing_coverage(grid, 100, {.radii_per_spacing = {}}).error().code, Errc::invalid_argument);
  grid[4].x() = std::nan("");
  EXPECT_EQ(tracing_coverage(grid, 100).error().code, Errc::invalid_argument);
  // A flat 18 x 18 mm grid: close to its true area of 324 mm^2.
  grid[4].x() = 8.0;
  const auto flat = tracing_coverage(grid, 324.0);
  ASSERT_TRUE(flat) << flat.error().message;
  EXPECT_NEAR(flat->fraction, 1.0, 0.1);
}

}  // namespace
}  // namespace ignav::registration
