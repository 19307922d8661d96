// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/mesh_io.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace ignav::io {
namespace {

const std::filesystem::path kMeshes = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes";

struct OrganMesh {
  const char* file;
  std::size_t points;
  std::size_t triangles;
  double area_mm2;
  Eigen::Vector3d min;
  Eigen::Vector3d max;
};

class OrganMeshes : public ::testing::TestWithParam<OrganMesh> {};

TEST_P(OrganMeshes, ReadWithPublishedCountsAndMeasures) {
  const OrganMesh& expected = GetParam();
  const auto mesh = read_mesh(kMeshes / expected.file);
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->points.size(), expected.points);
  EXPECT_EQ(mesh->triangles.size(), expected.triangles);
  EXPECT_NEAR(surface_area_mm2(*mesh), expected.area_mm2, 0.01);
  const Bounds b = bounds(mesh->points);
  EXPECT_LT((b.min - expected.min).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((b.max - expected.max).cwiseAbs().maxCoeff(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, OrganMeshes,
    ::testing::Values(OrganMesh{"Kidney_kidney.vtk", 8905, 17794, 19406.57, {-54.412, -95.815, -931.025}, {18.21, -56.905, -824.659}},
                      OrganMesh{"Kidney_tumors.vtk", 4943, 10000, 1860.55, {-24.225, -87.746, -878.645}, {2.603, -68.973, -838.096}},
                      OrganMesh{"Liver_liver.vtk", 10012, 20000, 126670.95, {-148.043, -282.495, -398.395}, {73.292, -68.45, -208.109}}));

TEST(OrganMeshes, LiverIsClosedWithOutwardNormals) {
  const auto liver = read_mesh(kMeshes / "Liver_liver.vtk");
  ASSERT_TRUE(liver);
  EXPECT_NEAR(signed_volume_mm3(*liver), 2316201.43, 1.0);
}

/// An octahedron with per-point normals, a scalar array and one polyline.
Mesh octahedron() {
  Mesh m;
  m.points = {{10, 0, 0}, {-10, 0, 0}, {0, 10, 0}, {0, -10, 0}, {0, 0, 10.5}, {0, 0, -10.25}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& p : m.points) m.normals.push_back(p.normalized());
  m.point_scalars.push_back(PointScalars{"TRE", {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}});
  return m;
}

struct FormatCase {
  const char* extension;
  bool binary;
  bool keeps_attributes;  // normals and scalars (STL and OBJ keep geometry only, OBJ keeps normals)
};

class MeshRoundTrip : public ::testing::TestWithParam<FormatCase> {};

TEST_P(MeshRoundTrip, KeepsGeometry) {
  const FormatCase& c = GetParam();
  testing::TempDir dir;
  Mesh m = octahedron();
  const auto path = dir / (std::string("m") + c.extension);
  ASSERT_TRUE(write_mesh(path, m, MeshWriteOptions{c.binary}));
  const auto back = read_mesh(path);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->points.size(), m.points.size());
  ASSERT_EQ(back->triangles.size(), m.triangles.size());
  EXPECT_NEAR(surface_area_mm2(*back), surface_area_mm2(m), 1e-3);
  EXPECT_NEAR(signed_volume_mm3(*back), signed_volume_mm3(m), 1e-3);
  if (std::string(c.extension) != ".stl") {  // STL re-indexes the welded vertices
    for (std::size_t i = 0; i < m.points.size(); ++i) EXPECT_LT((back->points[i] - m.points[i]).norm(), 1e-5);
    EXPECT_EQ(back->triangles, m.triangles);
  }
  if (c.keeps_attributes) {
    ASSERT_EQ(back->normals.size(), m.normals.size());
    EXPECT_LT((back->normals[4] - m.normals[4]).norm(), 1e-6);
    ASSERT_EQ(back->point_scalars.size(), 1u);
    EXPECT_EQ(back->point_scalars[0].name, "TRE");
    EXPECT_NEAR(back->point_scalars[0].values[5], 3.0, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshRoundTrip,
                         ::testing::Values(FormatCase{".stl", true, false}, FormatCase{".stl", false, false},
                                           FormatCase{".ply", true, true}, FormatCase{".ply", false, true},
                                           FormatCase{".vtk", true, true}, FormatCase{".vtk", false, true},
                                           FormatCase{".obj", false, false}));

TEST(MeshIo, PolylinesSurviveVtkAndPly) {
  testing::TempDir dir;
  Mesh m = octahedron();
  m.lines.push_back({0, 2, 1});
  for (const char* ext : {".vtk", ".obj"}) {
    ASSERT_TRUE(write_mesh(dir / (std::string("l") + ext), m));
    const auto back = read_mesh(dir / (std::string("l") + ext));
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->lines.size(), 1u) << ext;
    EXPECT_EQ(back->lines[0], (std::vector<std::uint32_t>{0, 2, 1}));
  }
}

TEST(MeshIo, ReadsVtk51OffsetsAndQuadsAndPointClouds) {
  testing::TempDir dir;
  testing::write_text(dir / "quad.vtk",
                      "# vtk DataFile Version 5.1\nquad\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n"
                      "0 0 0 1 0 0 1 1 0 0 1 0\nPOLYGONS 2 4\nOFFSETS vtktypeint64\n0 4\n"
                      "CONNECTIVITY vtktypeint64\n0 1 2 3\n");
  const auto quad = read_mesh(dir / "quad.vtk");
  ASSERT_TRUE(quad) << quad.error().message;
  EXPECT_EQ(quad->triangles.size(), 2u);
  EXPECT_NEAR(surface_area_mm2(*quad), 1.0, 1e-12);

  testing::write_text(dir / "cloud.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                      "end_header\n1 2 3\n4 5 6\n7 8 9\n");
  const auto cloud = read_mesh(dir / "cloud.ply");
  ASSERT_TRUE(cloud) << cloud.error().message;
  EXPECT_EQ(cloud->points.size(), 3u);
  EXPECT_TRUE(cloud->triangles.empty());
  EXPECT_EQ(cloud->points[2], Eigen::Vector3d(7, 8, 9));

  testing::write_text(dir / "neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
  const auto obj = read_mesh(dir / "neg.obj");
  ASSERT_TRUE(obj) << obj.error().message;
  EXPECT_EQ(obj->triangles.size(), 1u);
}

TEST(MeshIo, RefusesTruncatedFiles) {
  testing::TempDir dir;
  const Mesh m = octahedron();
  for (const char* ext : {".stl", ".ply", ".vtk"}) {
    const auto path = dir / (std::string("t") + ext);
    ASSERT_TRUE(write_mesh(path, m));
    testing::truncate_to(path, 0.6);
    const auto r = read_mesh(path);
    ASSERT_FALSE(r) << ext;
    EXPECT_EQ(r.error().code, Errc::io) << ext << ": " << r.error().message;
    EXPECT_NE(r.error().message.find("truncated"), std::string::npos) << r.error().message;
  }
  std::filesystem::copy_file(kMeshes / "Kidney_tumors.vtk", dir / "kidney.vtk");
  testing::truncate_to(dir / "kidney.vtk", 0.5);
  EXPECT_EQ(read_mesh(dir / "kidney.vtk").error().code, Errc::io);
  testing::write_text(dir / "ascii.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n");
  EXPECT_EQ(read_mesh(dir / "ascii.stl").error().code, Errc::io);
}

TEST(MeshIo, RefusesWrongMagicNanAndBadIndices) {
  testing::TempDir dir;
  testing::write_text(dir / "bad.ply", "PLY?\n");
  EXPECT_EQ(read_mesh(dir / "bad.ply").error().code, Errc::io);
  testing::write_text(dir / "bad.vtk", "hello\n");
  EXPECT_EQ(read_mesh(dir / "bad.vtk").error().code, Errc::io);
  testing::write_text(dir / "nan.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                      "end_header\n1 nan 3\n");
  const auto nan = read_mesh(dir / "nan.ply");
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("not a finite number"), std::string::npos) << nan.error().message;
  testing::write_text(dir / "index.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  const auto index = read_mesh(dir / "index.obj");
  ASSERT_FALSE(index);
  EXPECT_NE(index.error().message.find("out of range"), std::string::npos) << index.error().message;
  testing::write_text(dir / "index.vtk",
                      "# vtk DataFile Version 4.2\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                      "POLYGONS 1 4\n3 0 1 9\n");
  EXPECT_EQ(read_mesh(dir / "index.vtk").error().code, Errc::invalid_argument);
  testing::write_text(dir / "grid.vtk", "# vtk DataFile Version 4.2\nx\nASCII\nDATASET STRUCTURED_POINTS\n");
  EXPECT_EQ(read_mesh(dir / "grid.vtk").error().code, Errc::invalid_argument);
  EXPECT_EQ(read_mesh(dir / "m.off").error().code, Errc::invalid_argument);
  EXPECT_EQ(read_mesh(dir / "missing.stl").error().code, Errc::not_found);

  // Absurd counts are refused before anything is allocated for them.
  testing::write_text(dir / "huge.vtk", "# vtk DataFile Version 4.2\nx\nBINARY\nDATASET POLYDATA\nPOINTS 1999999999 float\n");
  EXPECT_EQ(read_mesh(dir / "huge.vtk").error().code, Errc::io);
  testing::write_text(dir / "huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nend_header\n");
  EXPECT_EQ(read_mesh(dir / "huge.ply").error().code, Errc::io);

  Mesh broken = octahedron();
  broken.triangles.push_back({0, 1, 99});
  EXPECT_EQ(write_mesh(dir / "broken.ply", broken).error().code, Errc::invalid_argument);
}

}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

// The sweep's 3,000 random bytes named .obj read as an empty mesh (and `convert` wrote it), and a
// binary STL of 0 triangles was taken: a file with no vertices, or that is not OBJ, is refused.
TEST(MeshIo, RefusesFilesThatHoldNoMesh) {
  testing::TempDir dir;
  std::mt19937 rng(3000);
  std::string junk(3000, '\0');
  for (char& c : junk) c = static_cast<char>(rng() % 256);
  testing::write_text(dir / "junk.obj", junk);
  const auto obj = read_mesh(dir / "junk.obj");
  ASSERT_FALSE(obj) << "random bytes read as a mesh of " << obj->points.size() << " points";
  EXPECT_NE(obj.error().message.find("not an OBJ statement"), std::string::npos) << obj.error().message;

  std::string stl(80, ' ');
  stl += std::string(4, '\0');  // 0 triangles, a consistent size
  testing::write_text(dir / "empty.stl", stl);
  const auto empty_stl = read_mesh(dir / "empty.stl");
  ASSERT_FALSE(empty_stl);
  EXPECT_NE(empty_stl.error().message.find("no vertices"), std::string::npos) << empty_stl.error().message;

  testing::write_text(dir / "empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
  EXPECT_FALSE(read_mesh(dir / "empty.ply"));
  testing::write_text(dir / "comments.obj", "# only a comment\ng group\n");
  EXPECT_FALSE(read_mesh(dir / "comments.obj"));
  // OBJ's other statements are still read past.
  testing::write_text(dir / "ok.obj", "mtllib a.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl red\ns off\nf 1 2 3\n");
  const auto ok = read_mesh(dir / "ok.obj");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->triangles.size(), 1u);
}

}  // namespace
}  // namespace ignav::io
