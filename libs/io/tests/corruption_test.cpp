// SPDX-License-Identifier: BSD-3-Clause
// Property: no corrupted file makes a reader crash, hang or return garbage. Valid files of every
// format ignav parses itself are mutated (bytes flipped, cut short, junk inserted) with fixed seeds;
// each reader must return either an error or a value that passes the same validation as a good file.
// Run under ASan/UBSan (make test-asan) this also catches out-of-bounds reads.
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

constexpr unsigned kSeed = 4242;
constexpr int kMutationsPerFile = 150;

std::string mutate(const std::string& good, std::mt19937& rng) {
  std::string bad = good;
  std::uniform_int_distribution<int> kind(0, 3);
  std::uniform_int_distribution<std::size_t> at(0, good.empty() ? 0 : good.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  switch (kind(rng)) {
    case 0:  // flip a few bytes
      for (int i = 0; i < 1 + byte(rng) % 8; ++i) bad[at(rng)] = static_cast<char>(byte(rng));
      break;
    case 1:  // cut short
      bad.resize(at(rng));
      break;
    case 2:  // insert junk
      bad.insert(at(rng), std::string(static_cast<std::size_t>(1 + byte(rng) % 16), static_cast<char>(byte(rng))));
      break;
    default:  // replace a digit with a non-number, or a number with nan
      for (std::size_t i = at(rng); i < bad.size(); ++i) {
        if (std::isdigit(static_cast<unsigned char>(bad[i]))) {
          bad.replace(i, 1, byte(rng) % 2 ? "nan" : "x");
          break;
        }
      }
  }
  return bad;
}

struct Case {
  std::string file;
  std::function<bool(const std::filesystem::path&)> write;  // writes a valid file
  std::function<bool(const std::filesystem::path&)> read;   // true: read succeeded and validated
};

Mesh small_mesh() {
  Mesh m;
  m.points = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.normals = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.point_scalars.push_back(PointScalars{"s", {1, 2, 3, 4}});
  return m;
}

bool mesh_ok(const Result<Mesh>& m) {
  if (!m) return false;
  for (const auto& p : m->points) EXPECT_TRUE(p.allFinite());
  for (const auto& t : m->triangles) {
    for (auto v : t) EXPECT_LT(v, m->points.size());
  }
  return true;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const std::string ext : {".stl", ".ply", ".vtk"}) {
    for (const bool binary : {true, false}) {
      out.push_back({std::string(binary ? "b" : "a") + ext,
                     [binary](const auto& p) { return bool(write_mesh(p, small_mesh(), MeshWriteOptions{binary})); },
                     [](const auto& p) { return mesh_ok(read_mesh(p)); }});
    }
  }
  out.push_back({"m.obj", [](const auto& p) { return bool(write_mesh(p, small_mesh())); },
                 [](const auto& p) { return mesh_ok(read_mesh(p)); }});
  const std::vector<Markup> markups{Markup{"Fiducial", "F", {{"A", {1, 2, 3}, true, ""}, {"B", {-4, 5.5, 6}, true, "d"}}}};
  for (const std::string name : {"p.mrk.json", "p.fcsv", "p.xyz"}) {
    out.push_back({name, [markups](const auto& p) { return bool(write_markups(p, markups)); },
                   [](const auto& p) {
                     const auto r = read_points(p);
                     if (!r) return false;
                     for (const auto& q : *r) EXPECT_TRUE(q.allFinite());
                     return true;
                   }});
  }
  const auto matrices_ok = [](const Result<std::vector<Eigen::Matrix4d>>& r) {
    if (!r) return false;
    for (const auto& T : *r) EXPECT_TRUE(T.allFinite());
    return true;
  };
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = so3_exp(Eigen::Vector3d(0.1, 0.2, 0.3));
  T.topRightCorner<3, 1>() = Eigen::Vector3d(10, 20, 30);
  out.push_back({"t.txt", [T](const auto& p) { return bool(write_matrices(p, {T, T})); },
                 [matrices_ok](const auto& p) { return matrices_ok(read_matrices(p)); }});
  out.push_back({"t.tfm", [T](const auto& p) { return bool(write_itk_transform(p, T)); },
                 [matrices_ok](const auto& p) { return matrices_ok(read_matrices(p)); }});
  out.push_back({"t.json", [T](const auto& p) { return bool(write_transforms_json(p, {{"AToB", T}})); },
                 [matrices_ok](const auto& p) { return matrices_ok(read_matrices(p)); }});
  Sequence s;
  for (int i = 0; i < 4; ++i) {
    SequenceFrame f;
    f.timestamp_s = i * 0.1;
    f.transforms["StylusToTracker"] = SequenceTransform{T, ToolStatus::ok};
    s.frames.push_back(f);
  }
  s.images.width = 3;
  s.images.height = 2;
  s.images.pixels.assign(3 * 2 * 4, 7);
  for (const std::string name : {"r.igs.mha", "r.seq.nrrd"}) {
    out.push_back({name, [s](const auto& p) { return bool(write_sequence(p, s)); },
                   [](const auto& p) {
                     const auto r = read_sequence(p);
                     if (!r) return false;
                     for (const auto& f : r->frames) {
                       EXPECT_TRUE(std::isfinite(f.timestamp_s));
                       for (const auto& [wire, t] : f.transforms) EXPECT_TRUE(t.T.allFinite()) << wire;
                     }
                     if (r->images.width * r->images.height > 0) {
                       EXPECT_EQ(r->images.pixels.size(), r->images.width * r->images.height * r->frames.size());
                     }
                     return true;
                   }});
  }
  CameraIntrinsics c;
  c.image_width = 640;
  c.image_height = 480;
  c.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  c.distortion = {0.1, -0.2, 0, 0, 0.05};
  for (const std::string name : {"c.yml", "c.json"}) {
    out.push_back({name, [c](const auto& p) { return bool(write_camera_intrinsics(p, c)); },
                   [](const auto& p) {
                     const auto r = read_camera_intrinsics(p);
                     if (!r) return false;
                     EXPECT_GT(r->K(0, 0), 0);
                     EXPECT_GT(r->image_width, 0);
                     return true;
                   }});
  }
  const std::vector<ToolDefinition> tools{ToolDefinition{"Stylus", "DICT_4X4_50", {MarkerDefinition{1, 30, Rigid3::Identity()}}, std::nullopt}};
  out.push_back({"tools.json", [tools](const auto& p) { return bool(write_tool_definitions(p, tools)); },
                 [](const auto& p) { return bool(read_tool_definitions(p)); }});
  return out;
}

TEST(CorruptFiles, ReadersReturnErrorsNeverCrash) {
  testing::TempDir dir;
  std::mt19937 rng(kSeed);
  for (const Case& c : cases()) {
    const auto good = dir / c.file;
    ASSERT_TRUE(c.write(good)) << c.file;
    ASSERT_TRUE(c.read(good)) << c.file << " must read before it is corrupted";
    const std::string bytes = testing::read_text(good);
    int refused = 0;
    for (int i = 0; i < kMutationsPerFile; ++i) {
      const auto bad = dir / ("bad_" + c.file);
      testing::write_text(bad, mutate(bytes, rng));
      refused += c.read(bad) ? 0 : 1;
    }
    // Most corruptions must be noticed; a few (a flipped digit) legitimately still parse.
    EXPECT_GT(refused, kMutationsPerFile / 5) << c.file << ": only " << refused << " of " << kMutationsPerFile
                                              << " corrupted files were refused (seed " << kSeed << ")";
  }
}

}  // namespace
}  // namespace ignav::io
