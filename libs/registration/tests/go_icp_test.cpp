// SPDX-License-Identifier: BSD-3-Clause
// Go-ICP on the real kidney surface (SciKit-Surgery's model): a traced patch turned and moved far
// from the model, found again without an initial alignment, where plain ICP from identity fails.
#include "ignav/registration/go_icp.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"

namespace ignav::registration {
namespace {

const std::filesystem::path kKidney = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk";

struct Scene {
  Mesh mesh;
  SurfaceModel model;
  DistanceField field;
  std::vector<Eigen::Vector3d> patch;  ///< model-space points of a traced region
};

const Scene& kidney() {
  static const Scene scene = [] {
    auto mesh = io::read_mesh(kKidney);
    EXPECT_TRUE(mesh) << mesh.error().message;
    auto model = SurfaceModel::from_mesh(*mesh, 1.0);
    EXPECT_TRUE(model) << model.error().message;
    auto field = DistanceField::build(*model);
    EXPECT_TRUE(field) << field.error().message;
    Eigen::Vector3d lo = mesh->points[0], hi = mesh->points[0];
    for (const auto& p : mesh->points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // A tracing over the lower half of the kidney (in y), thinned to 4 mm: 540 points.
    std::vector<Eigen::Vector3d> side;
    for (const auto& p : mesh->points) {
      if (p.y() < lo.y() + 0.55 * (hi.y() - lo.y())) side.push_back(p);
    }
    auto patch = downsample(side, 4.0);
    EXPECT_TRUE(patch);
    return Scene{*mesh, *model, *field, *patch};
  }();
  return scene;
}

/// The patch as a tracker would see it: turned by the rotation vector r, moved by t, with 0.3 mm
/// of noise per axis from the seed.
struct Tracing {
  Rigid3 T_points_model = Rigid3::Identity();
  std::vector<Eigen::Vector3d> points;
};
Tracing trace(const Scene& s, unsigned seed, const Eigen::Vector3d& r, const Eigen::Vector3d& t) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.3);
  Tracing out;
  out.T_points_model.linear() = so3_exp(r);
  out.T_points_model.translation() = t;
  for (const auto& p : s.patch) out.points.push_back(out.T_points_model * p + Eigen::Vector3d(g(rng), g(rng), g(rng)));
  return out;
}

/// TRE over the whole organ: where the estimate puts each model vertex, seen in the tracker's space.
double tre_rms(const Rigid3& T_est, const Rigid3& T_true, const Mesh& mesh) {
  double sq = 0;
  for (const auto& p : mesh.points) {
    const Eigen::Vector3d q = T_true.inverse() * p;
    sq += (T_est * q - p).squaredNorm();
  }
  return std::sqrt(sq / static_cast<double>(mesh.points.size()));
}

TEST(GoIcp, FindsAFarTurnedTracingWithoutAnInitialAlignment) {
  const Scene& s = kidney();
  std::printf("kidney: %zu samples, field cell %.2f mm, patch %zu points\n", s.model.size(), s.field.cell_mm(), s.patch.size());
  // Where the tracker sees the organ: turned by 126 degrees and 175 mm away.
  const auto [T_points_model, traced] = trace(s, 3, Eigen::Vector3d(0.4, -1.0, 0.7).normalized() * 2.2, Eigen::Vector3d(150, -80, 40));
  const Rigid3 T_true = T_points_model.inverse();

  // Plain ICP from identity either gives up (its pairs collapse onto a patch) or lands far off.
  auto plain = icp(s.model, traced);
  if (plain) {
    std::printf("plain ICP from identity: TRE %.1f mm\n", tre_rms(plain->T_model_points, T_true, s.mesh));
    EXPECT_GT(tre_rms(plain->T_model_points, T_true, s.mesh), 10.0);
  }

  // The default tolerance (0.02 mm^2 per point, half the error this tracing has at its true pose),
  // so that the proof takes a real search.
  GoIcpOptions strict;
  strict.time_limit_s = 600;  // what is checked is the search, not its speed: a loaded machine must not stop it
  const auto r = go_icp(s.model, s.field, traced, strict);
  ASSERT_TRUE(r) << r.error().message;
  std::printf("Go-ICP: %.3f s, %zu rotation and %zu translation cubes, %d ICP runs, bounds %.1f / %.1f mm^2, optimal %d (%zu cubes "
              "unresolved, within %.2f mm), RMS %.3f mm, TRE %.3f mm\n",
              r->seconds, r->rotation_cubes, r->translation_cubes, r->icp_runs, r->lower_bound_mm2, r->upper_bound_mm2, r->optimal,
              r->unresolved_cubes, r->unresolved_within_mm, r->rms_mm, tre_rms(r->T_model_points, T_true, s.mesh));
  const auto energy = [&](const Rigid3& T) {
    std::vector<double> d;
    for (const auto& p : traced) d.push_back(std::pow(s.field.distance(T * p), 2));
    std::sort(d.begin(), d.end());
    double e = 0;
    for (std::size_t i = 0; i < d.size() * 9 / 10; ++i) e += d[i];
    return e / static_cast<double>(d.size() * 9 / 10);
  };
  std::printf("MSE at truth %.3f, at the result %.3f mm^2\n", energy(T_true), energy(r->T_model_points));
  // The bounds met, the search proved its answer, and it is the true pose (sized from the run:
  // TRE 0.1 mm, RMS 0.25 mm over the kept points).
  EXPECT_TRUE(r->optimal);
  EXPECT_EQ(r->tolerance_mm2, 0.02);
  EXPECT_LE(r->upper_bound_mm2 - r->lower_bound_mm2, r->tolerance_mm2 * 45 + 1e-9);
  EXPECT_GT(r->upper_bound_mm2, 1.5 * r->tolerance_mm2 * 45) << "a best error within the tolerance would stop the search at once, proving nothing";
  EXPECT_GT(r->rotation_cubes, 100u) << "the tolerance is meant to need a real search, not the first bound";
  // What the search could not rule out lies around the answer (sized from the run: 5 mm, the basin_mm default), not
  // in another basin: a pose turned over or slid along the organ would move points by tens of mm.
  EXPECT_GT(r->unresolved_cubes, 0u);
  EXPECT_LT(r->unresolved_within_mm, 8.0);
  EXPECT_LT(tre_rms(r->T_model_points, T_true, s.mesh), 1.0);
  EXPECT_LT(r->rms_mm, 0.6);
  EXPECT_NEAR(r->inlier_fraction, 0.9, 0.01);

  // Without handing open translations to the children (the paper's plain nested search, at a
  // looser tolerance to keep the test short) the same answer, and proofs that agree: each says no
  // pose fits better than its own best by more than its tolerance, and the other search found a
  // pose at its best. (How many cubes each needs depends on the order in which the bests turn up,
  // so the counts are not compared.)
  GoIcpOptions plain_nested = strict;
  plain_nested.max_open_translations = 0;
  plain_nested.tolerance_mm2 = 0.03;
  const auto p = go_icp(s.model, s.field, traced, plain_nested);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->optimal);
  EXPECT_LT(tre_rms(p->T_model_points, T_true, s.mesh), 1.0);
  constexpr double kKept = 45;  // of the 50 search points
  EXPECT_GE(p->upper_bound_mm2, r->upper_bound_mm2 - strict.tolerance_mm2 * kKept - 1e-9);
  EXPECT_GE(r->upper_bound_mm2, p->upper_bound_mm2 - plain_nested.tolerance_mm2 * kKept - 1e-9);
  std::printf("plain nested search: %.3f s, %zu rotation and %zu translation cubes, %zu unresolved within %.2f mm\n", p->seconds,
              p->rotation_cubes, p->translation_cubes, p->unresolved_cubes, p->unresolved_within_mm);
}

// A point-cloud model (the kidney's vertices, no faces, no normals, as Go-ICP's demo data and
// scans come): the field measures distances to the points themselves, the final polish runs point
// to point, and the far-turned tracing is found as on the mesh.
TEST(GoIcp, FindsTheTracingOnAPointCloudModel) {
  const Scene& s = kidney();
  Mesh cloud;
  cloud.points = s.mesh.points;
  auto model = SurfaceModel::from_mesh(cloud);
  ASSERT_TRUE(model) << model.error().message;
  EXPECT_EQ(model->kind(), ModelKind::point_cloud);
  EXPECT_FALSE(model->has_normals());
  EXPECT_EQ(model->size(), s.mesh.points.size());
  EXPECT_EQ(model->surface_area_mm2(), 0.0);
  auto field = DistanceField::build(*model);
  ASSERT_TRUE(field) << field.error().message;
  // Far from a point the field is the distance to the nearest point, not to a plane through it.
  const Eigen::Vector3d above = s.mesh.points[0] + Eigen::Vector3d(0, 0, 40);
  double nearest = 1e9;
  for (const auto& p : s.mesh.points) nearest = std::min(nearest, (p - above).norm());
  EXPECT_NEAR(field->distance(above), nearest, 0.05 * nearest);
  const auto [T_points_model, traced] = trace(s, 3, Eigen::Vector3d(0.4, -1.0, 0.7).normalized() * 2.2, Eigen::Vector3d(150, -80, 40));
  const Rigid3 T_true = T_points_model.inverse();
  GoIcpOptions o;
  o.tolerance_mm2 = 0.1;  // the tracing's 0.3 mm noise measured to points (not planes) is ~0.25 mm^2 at the truth
  o.time_limit_s = 600;
  const auto r = go_icp(*model, *field, traced, o);
  ASSERT_TRUE(r) << r.error().message;
  std::printf("Go-ICP on the vertex cloud: %.3f s, %zu rotation cubes, optimal %d, RMS %.3f mm, TRE %.3f mm\n", r->seconds, r->rotation_cubes,
              r->optimal, r->rms_mm, tre_rms(r->T_model_points, T_true, s.mesh));
  EXPECT_TRUE(r->optimal);
  EXPECT_GT(r->rotation_cubes, 100u);
  EXPECT_LT(tre_rms(r->T_model_points, T_true, s.mesh), 1.5);
  // ICP on it is point to point, whatever was asked.
  IcpOptions from_answer;
  from_answer.initial = r->T_model_points;
  const auto polish = icp(*model, traced, from_answer);
  ASSERT_TRUE(polish) << polish.error().message;
  EXPECT_EQ(polish->metric, IcpMetric::point_to_point);
  EXPECT_LT(tre_rms(polish->T_model_points, T_true, s.mesh), 1.5);
}

TEST(GoIcp, PointCloudModelsRefuseWhatCannotBeOne) {
  std::vector<Eigen::Vector3d> few(9, Eigen::Vector3d::Zero());
  EXPECT_NE(SurfaceModel::from_points(few).error().message.find("at least 10 points, got 9"), std::string::npos);
  std::vector<Eigen::Vector3d> same(20, Eigen::Vector3d(1, 2, 3));
  EXPECT_NE(SurfaceModel::from_points(same).error().message.find("the same point"), std::string::npos);
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 20; ++i) line.emplace_back(i, 0.5 * i, 0);
  line[7].y() = std::nan("");
  EXPECT_NE(SurfaceModel::from_points(line).error().message.find("point 7"), std::string::npos);
  line[7].y() = 3.5;
  std::vector<Eigen::Vector3d> normals(19, Eigen::Vector3d::UnitZ());
  EXPECT_NE(SurfaceModel::from_points(line, normals).error().message.find("19 normals for 20 points"), std::string::npos);
  normals.push_back(Eigen::Vector3d::Zero());
  EXPECT_NE(SurfaceModel::from_points(line, normals).error().message.find("point 19 has a normal of length 0"), std::string::npos);
  normals.back() = Eigen::Vector3d(0, 0, 2);
  const auto with_normals = SurfaceModel::from_points(line, normals);
  ASSERT_TRUE(with_normals) << with_normals.error().message;
  EXPECT_TRUE(with_normals->has_normals());
  EXPECT_NEAR(with_normals->normal(19).norm(), 1.0, 1e-12);
  EXPECT_EQ(SurfaceModel::from_mesh(Mesh{}).error().code, Errc::invalid_argument);
}

// With the paper's own tolerance (an MSE of 0.001 on points scaled into [-1, 1]^3) the search stops
// as soon as a pose fits within it: here at once, and the pose is the true one. (The tolerance is
// above this tracing's own error, so the stop proves little; the strict default above proves.)
TEST(GoIcp, ThePapersToleranceStopsOnceAPoseFitsWithinIt) {
  const Scene& s = kidney();
  const auto [T_points_model, traced] = trace(s, 3, Eigen::Vector3d(0.4, -1.0, 0.7).normalized() * 2.2, Eigen::Vector3d(150, -80, 40));
  GoIcpOptions paper;
  paper.tolerance_mm2 = 0;
  const auto r = go_icp(s.model, s.field, traced, paper);
  ASSERT_TRUE(r) << r.error().message;
  const double half = 0.5 * (s.field.upper() - s.field.lower()).maxCoeff();
  EXPECT_NEAR(r->tolerance_mm2, 0.001 * half * half, 1e-9);
  EXPECT_NEAR(r->tolerance_mm2, 2.8, 0.2) << "the kidney is about 106 mm long";
  EXPECT_TRUE(r->optimal);
  EXPECT_LT(r->rotation_cubes, 100u) << "it stops at its first pose that fits within the tolerance";
  EXPECT_LT(tre_rms(r->T_model_points, T_points_model.inverse(), s.mesh), 1.0);
  GoIcpOptions bad;
  bad.tolerance_mm2 = -1;
  EXPECT_FALSE(go_icp(s.model, s.field, traced, bad));
  bad.tolerance_mm2 = 0;
  bad.tolerance_normalized = 0;
  EXPECT_FALSE(go_icp(s.model, s.field, traced, bad));
}

// The outer search bounds each round of rotation cubes in parallel and takes them in order, so the
// answer, the proof and every count are the same on one thread as on several.
TEST(GoIcp, TheSameAnswerAndProofOnAnyNumberOfThreads) {
  const Scene& s = kidney();
  const auto [T_points_model, traced] = trace(s, 11, Eigen::Vector3d(-0.8, 0.3, 0.5).normalized() * 1.7, Eigen::Vector3d(-60, 120, 15));
  GoIcpOptions options;
  options.outlier_fraction = 0;  // untrimmed at the default tolerance: a real search (over 15,000 rotation cubes), kept short
  options.time_limit_s = 600;
  const auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    Result<GoIcpResult> r = fail(Errc::invalid_argument, "not run");
    arena.execute([&] { r = go_icp(s.model, s.field, traced, options); });
    return r;
  };
  const auto one = run(1);
  const auto many = run(4);
  ASSERT_TRUE(one && many);
  std::printf("1 thread: %.3f s; 4 threads: %.3f s; %zu rotation and %zu translation cubes, optimal %d\n", one->seconds, many->seconds,
              one->rotation_cubes, one->translation_cubes, one->optimal);
  EXPECT_TRUE(one->optimal);
  EXPECT_GT(one->rotation_cubes, 100u) << "a search, not the first bound";
  EXPECT_LT(tre_rms(one->T_model_points, T_points_model.inverse(), s.mesh), 1.0);
  EXPECT_EQ(one->T_model_points.matrix(), many->T_model_points.matrix());
  EXPECT_EQ(one->upper_bound_mm2, many->upper_bound_mm2);
  EXPECT_EQ(one->lower_bound_mm2, many->lower_bound_mm2);
  EXPECT_EQ(one->rotation_cubes, many->rotation_cubes);
  EXPECT_EQ(one->translation_cubes, many->translation_cubes);
  EXPECT_EQ(one->icp_runs, many->icp_runs);
  EXPECT_EQ(one->unresolved_cubes, many->unresolved_cubes);
  EXPECT_EQ(one->optimal, many->optimal);
}

// The answer's own neighbourhood: rotation cubes whose poses all stay within basin_mm of the best
// pose are not split further. The search then needs fewer cubes and proves the same answer, and
// what it leaves unresolved is still reported (at least out to where those cubes reach).
TEST(GoIcp, LeavingTheAnswersNeighbourhoodUnsplitProvesTheSameAnswerWithFewerCubes) {
  const Scene& s = kidney();
  const auto [T_points_model, traced] = trace(s, 11, Eigen::Vector3d(-0.8, 0.3, 0.5).normalized() * 1.7, Eigen::Vector3d(-60, 120, 15));
  GoIcpOptions finest;
  finest.outlier_fraction = 0;
  finest.time_limit_s = 600;
  finest.basin_mm = 0;
  GoIcpOptions basin = finest;
  basin.basin_mm = 5;
  const auto a = go_icp(s.model, s.field, traced, finest);
  const auto b = go_icp(s.model, s.field, traced, basin);
  ASSERT_TRUE(a && b);
  std::printf("finest: %.3f s, %zu rotation and %zu translation cubes, unresolved within %.2f mm; basin 5 mm: %.3f s, %zu and %zu, within "
              "%.2f mm\n",
              a->seconds, a->rotation_cubes, a->translation_cubes, a->unresolved_within_mm, b->seconds, b->rotation_cubes, b->translation_cubes,
              b->unresolved_within_mm);
  EXPECT_TRUE(a->optimal && b->optimal);
  EXPECT_LT(tre_rms(b->T_model_points, T_points_model.inverse(), s.mesh), 1.0);
  // Both proofs hold, so neither best can be below the other's by more than the tolerance.
  const double gap = finest.tolerance_mm2 * 50 + 1e-9;
  EXPECT_GE(a->upper_bound_mm2, b->upper_bound_mm2 - gap);
  EXPECT_GE(b->upper_bound_mm2, a->upper_bound_mm2 - gap);
  EXPECT_LT(b->translation_cubes, a->translation_cubes);
  EXPECT_GT(b->unresolved_cubes, 0u);
  EXPECT_GE(b->unresolved_within_mm, std::min(5.0, a->unresolved_within_mm) - 1e-9) << "the cubes set aside are reported";
  EXPECT_LT(b->unresolved_within_mm, 8.0);
  // What it leaves open is no wider than the basin, or than what the finest search leaves open
  // (sized from the run: 5.00 mm against 3.28 mm and the 5 mm basin).
  EXPECT_LE(b->unresolved_within_mm, std::max(5.0, a->unresolved_within_mm) + 0.05);
}

TEST(GoIcp, DistanceFieldAgreesWithTheKdTree) {
  const Scene& s = kidney();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d lo = s.field.lower(), hi = s.field.upper();
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p = lo + (hi - lo).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const double exact = std::sqrt(s.model.nearest(p).second);
    worst = std::max(worst, std::abs(s.field.distance(p) - exact));
    const auto [d, nearest] = s.field.lookup(p);
    EXPECT_LE((s.model.point(nearest) - p).norm(), exact + 2 * s.field.cell_mm());
  }
  std::printf("field vs k-d tree: worst %.3f mm (cell %.3f mm)\n", worst, s.field.cell_mm());
  EXPECT_LT(worst, std::sqrt(3.0) * s.field.cell_mm());
  // Outside the grid the distance still grows with the distance from the model.
  EXPECT_GT(s.field.distance(hi + Eigen::Vector3d(500, 0, 0)), 400.0);
}

/// Distance from p to triangle (a, b, c): the nearest point is inside the face, on an edge or at a
/// corner; each edge's nearest point is clamped to the edge, and inside the face it is the plane's.
double triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const auto segment = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const Eigen::Vector3d e = v - u;
    const double t = std::clamp((p - u).dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
    return (p - (u + t * e)).norm();
  };
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double area2 = n.squaredNorm();
  if (area2 > 1e-300) {
    const Eigen::Vector3d q = p - n * (p - a).dot(n) / area2;  // p's foot on the plane
    const double wa = (b - q).cross(c - q).dot(n), wb = (c - q).cross(a - q).dot(n), wc = (a - q).cross(b - q).dot(n);
    if (wa >= 0 && wb >= 0 && wc >= 0) return (p - q).norm();
  }
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

double mesh_distance(const Mesh& mesh, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    best = std::min(best, triangle_distance(p, mesh.points[static_cast<std::size_t>(t[0])], mesh.points[static_cast<std::size_t>(t[1])],
                                            mesh.points[static_cast<std::size_t>(t[2])]));
  }
  return best;
}

// Near the surface, where the search decides, the field is the surface's own distance: points
// placed up to 4 mm off it along the normal (inside and out), measured against the exact distance
// to the mesh's triangles.
TEST(GoIcp, DistanceFieldMeasuresTheSurfaceNearIt) {
  const Scene& s = kidney();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-4.0, 4.0), jitter(-0.5, 0.5);
  std::uniform_int_distribution<std::size_t> pick(0, s.model.size() - 1);
  double worst = 0, sq = 0, worst_near = 0;
  constexpr int kPoints = 400;
  for (int k = 0; k < kPoints; ++k) {
    const std::size_t i = pick(rng);
    const Eigen::Vector3d p = s.model.point(i) + off(rng) * s.model.normal(i) + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
    const double exact = mesh_distance(s.mesh, p);
    const double e = std::abs(s.field.distance(p) - exact);
    worst = std::max(worst, e);
    if (exact < 1.0) worst_near = std::max(worst_near, e);
    sq += e * e;
  }
  const double rms = std::sqrt(sq / kPoints);
  std::printf("field vs mesh within 4 mm: RMS %.3f mm, worst %.3f mm, worst within 1 mm of the surface %.3f mm (cell %.2f, disk %.2f mm)\n", rms,
              worst, worst_near, s.field.cell_mm(), s.field.disk_mm());
  // Sized from the run (RMS 0.10, within 1 mm 0.25, worst 0.77 mm: where the surface curves
  // within a few mm, the sample nearest the cell's centre is not the one nearest the point).
  EXPECT_LT(rms, 0.15);
  EXPECT_LT(worst_near, 0.4);
  EXPECT_LT(worst, 1.0);
}

TEST(GoIcp, BadInput) {
  const Scene& s = kidney();
  std::vector<Eigen::Vector3d> few(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(go_icp(s.model, s.field, few).error().code, Errc::invalid_argument);
  std::vector<Eigen::Vector3d> nan = s.patch;
  nan[3].y() = std::nan("");
  EXPECT_EQ(go_icp(s.model, s.field, nan).error().code, Errc::invalid_argument);
  GoIcpOptions bad;
  bad.outlier_fraction = 0.7;
  EXPECT_EQ(go_icp(s.model, s.field, s.patch, bad).error().code, Errc::invalid_argument);
  bad = {};
  bad.basin_mm = -1;
  EXPECT_EQ(go_icp(s.model, s.field, s.patch, bad).error().code, Errc::invalid_argument);
  bad.basin_mm = std::nan("");
  EXPECT_EQ(go_icp(s.model, s.field, s.patch, bad).error().code, Errc::invalid_argument);
  EXPECT_EQ(DistanceField::build(s.model, -1.0).error().code, Errc::invalid_argument);
  EXPECT_EQ(DistanceField::build(s.model, 1e-3).error().code, Errc::invalid_argument);  // far too many cells
}

}  // namespace
}  // namespace ignav::registration
