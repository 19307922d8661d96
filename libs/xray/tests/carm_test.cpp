// SPDX-License-Identifier: BSD-3-Clause
// The C-arm's geometry (core/carm.hpp) and its files (io/carm_io.hpp): the projection matrix
// against the rays it stands for, the standard views, the checks, and the files round trip.
#include "ignav/core/carm.hpp"

#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "ignav/io/carm_io.hpp"

namespace ignav {
namespace {

TEST(Carm, EveryPointOnAPixelsRayProjectsOntoThatPixel) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (const double angle : {0.0, 90.0, 37.0, -120.0}) {
    const CarmView v = standard_view("V", angle);
    ASSERT_TRUE(check_view(v));
    for (int k = 0; k < 50; ++k) {
      const double col = u(rng) * 511, row = u(rng) * 511;
      const Eigen::Vector3d p = pixel_centre(v, col, row);
      for (const double t : {0.2, 0.5, 0.9, 1.0}) {
        const auto px = project(v, v.source_mm + t * (p - v.source_mm));
        ASSERT_TRUE(px);
        EXPECT_NEAR(px->x(), col, 1e-6);
        EXPECT_NEAR(px->y(), row, 1e-6);
      }
    }
    EXPECT_FALSE(project(v, v.source_mm - (pixel_centre(v, 10, 10) - v.source_mm))) << "behind the source";
  }
}

TEST(Carm, TheStandardViewsStandWhereTheirNamesSay) {
  const StandardViewGeometry g;
  const CarmView ap = standard_view("AP", 0, g), lateral = standard_view("LAT", 90, g);
  EXPECT_LT((ap.source_mm - Eigen::Vector3d(0, 600, 0)).norm(), 1e-9) << "AP: the source posterior";
  EXPECT_LT((lateral.source_mm - Eigen::Vector3d(600, 0, 0)).norm(), 1e-9) << "lateral: the source on the patient's left";
  const auto centre = project(ap, Eigen::Vector3d::Zero());
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 255.5, 1e-9) << "the isocentre at the image's centre";
  EXPECT_NEAR(centre->y(), 255.5, 1e-9);
  const auto head = project(ap, Eigen::Vector3d(0, 0, 50));
  ASSERT_TRUE(head);
  EXPECT_LT(head->y(), centre->y()) << "the head at the top";
  EXPECT_NEAR(centre->y() - head->y(), 50 * 1000.0 / 600.0 / 0.6, 1e-6) << "magnified by SDD/SID";
  EXPECT_NEAR((pixel_centre(ap, 255.5, 255.5) - ap.source_mm).norm(), 1000, 1e-9);
}

TEST(Carm, BadGeometryIsNamed) {
  CarmView v = standard_view("AP", 0);
  CarmView on = v;
  on.source_mm = pixel_centre(v, 100, 100) + 0.5 * v.detector_u;
  const auto a = check_view(on);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("detector's plane"), std::string::npos) << a.error().message;
  CarmView skew = v;
  skew.detector_v = (v.detector_v + 0.1 * v.detector_u).normalized();
  EXPECT_NE(check_view(skew).error().message.find("perpendicular"), std::string::npos);
  CarmView longer = v;
  longer.detector_u *= 2;
  EXPECT_NE(check_view(longer).error().message.find("unit"), std::string::npos);
  CarmView empty = v;
  empty.size_px = {0, 10};
  EXPECT_NE(check_view(empty).error().message.find("size_px"), std::string::npos);
  CarmView nan = v;
  nan.source_mm.x() = std::nan("");
  EXPECT_FALSE(check_view(nan));
}

class CarmFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) / ("ignav_carm_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(CarmFiles, GeometryAndRadiographsRoundTrip) {
  std::vector<CarmView> views{standard_view("AP", 0), standard_view("LAT", 90), standard_view("OBL", 45)};
  for (auto& v : views) v.image = v.name + ".nrrd";
  ASSERT_TRUE(io::write_carm_geometry(dir_ / "geometry.json", views));
  auto back = io::read_carm_geometry(dir_ / "geometry.json");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ((*back)[i].name, views[i].name);
    EXPECT_LT((projection_matrix((*back)[i]) - projection_matrix(views[i])).norm(), 1e-9);
  }
  EXPECT_EQ(io::view_image_path(dir_ / "geometry.json", (*back)[1]), dir_ / "LAT.nrrd");

  Radiograph r{7, 5, {}};
  for (int i = 0; i < 35; ++i) r.values.push_back(0.25f * static_cast<float>(i));
  for (const char* name : {"r.nrrd", "r.mha"}) {
    ASSERT_TRUE(io::write_radiograph(dir_ / name, r, {0.6, 0.6})) << name;
    auto read = io::read_radiograph(dir_ / name);
    ASSERT_TRUE(read) << read.error().message;
    EXPECT_EQ(read->columns, 7);
    EXPECT_EQ(read->rows, 5);
    EXPECT_EQ(read->values, r.values);
  }
  std::ifstream header(dir_ / "r.nrrd");
  std::string text((std::istreambuf_iterator<char>(header)), {});
  EXPECT_NE(text.find("dimension: 2"), std::string::npos) << "a 2D NRRD";
}

TEST_F(CarmFiles, BadFilesAreNamed) {
  std::ofstream(dir_ / "g.json") << R"({"views": [{"name": "AP", "source_mm": [0, 600, 0], "detector_origin_mm": [0, -400, 0],
      "detector_u": [1, 0, 0], "detector_v": [0, 0, -1], "pixel_mm": [0.6, 0.6], "size_px": [512.5, 512]}]})";
  auto half = io::read_carm_geometry(dir_ / "g.json");
  ASSERT_FALSE(half);
  EXPECT_NE(half.error().message.find("size_px"), std::string::npos) << half.error().message;
  EXPECT_NE(half.error().message.find("AP"), std::string::npos);
  std::ofstream(dir_ / "h.json") << R"({"views": [{"name": "AP", "source_mm": [0, 600], "detector_origin_mm": [0, -400, 0],
      "detector_u": [1, 0, 0], "detector_v": [0, 0, -1], "pixel_mm": [0.6, 0.6], "size_px": [512, 512]}]})";
  EXPECT_NE(io::read_carm_geometry(dir_ / "h.json").error().message.find("source_mm"), std::string::npos);
  std::ofstream(dir_ / "i.json") << R"({"views": []})";
  EXPECT_FALSE(io::read_carm_geometry(dir_ / "i.json"));
  Radiograph nan{2, 2, {0, 1, std::nanf(""), 3}};
  EXPECT_FALSE(io::write_radiograph(dir_ / "nan.nrrd", nan, {1, 1}));
  auto flat = io::flat_field(Radiograph{2, 1, {1000.0f, 0.0f}}, 1000.0);
  ASSERT_TRUE(flat);
  EXPECT_FLOAT_EQ(flat->values[0], 0.0f);
  EXPECT_NEAR(flat->values[1], -std::log(1e-6), 1e-4) << "no infinity where no photon arrived";
}

}  // namespace
}  // namespace ignav
