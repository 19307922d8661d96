// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/transform_io.hpp"

#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

Eigen::Matrix4d sample(double angle, const Eigen::Vector3d& t) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0.3, -0.2, 0.9).normalized() * angle);
  T.translation() = t;
  return T.matrix();
}

TEST(MatrixText, ReadsRowsOnOneLineOrFourAndCommas) {
  const std::string four_rows = "1 0 0 10\n0 1 0 20\n0 0 1 30\n0 0 0 1\n";
  const std::string one_line = "# pose 2\n1,0,0,-1, 0,1,0,-2, 0,0,1,-3, 0,0,0,1\n";
  const auto m = parse_matrices(four_rows + one_line);
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0](0, 3), 10.0);
  EXPECT_EQ((*m)[0](2, 3), 30.0);
  EXPECT_EQ((*m)[1](1, 3), -2.0);
}

TEST(MatrixText, RefusesPartialMatricesNanAndBadLastRows) {
  const auto partial = parse_matrices("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 5 6 7");
  ASSERT_FALSE(partial);
  EXPECT_NE(partial.error().message.find("19 numbers"), std::string::npos) << partial.error().message;
  const auto nan = parse_matrices("1 0 0 0\n0 1 0 0\n0 0 nan 0\n0 0 0 1\n");
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("line 3"), std::string::npos) << nan.error().message;
  EXPECT_FALSE(parse_matrices("1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1"));
  EXPECT_FALSE(parse_matrices("# nothing\n"));
}

TEST(MatrixText, RoundTripsAndReadsFoldersInNaturalOrder) {
  testing::TempDir dir;
  const std::vector<Eigen::Matrix4d> T{sample(0.1, {1, 2, 3}), sample(2.5, {-100.125, 0.5, 1e3}),
                                       sample(3.14159, {0, 0, 0})};
  ASSERT_TRUE(write_matrices(dir / "all.txt", T));
  const auto back = read_matrices(dir / "all.txt");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ((*back)[i], T[i]);  // shortest exact text

  std::filesystem::create_directory(dir / "poses");
  ASSERT_TRUE(write_matrices(dir / "poses" / "pose10.txt", {T[2]}));
  ASSERT_TRUE(write_matrices(dir / "poses" / "pose2.txt", {T[1]}));
  ASSERT_TRUE(write_matrices(dir / "poses" / "pose1.txt", {T[0]}));
  const auto folder = read_matrices(dir / "poses");
  ASSERT_TRUE(folder) << folder.error().message;
  ASSERT_EQ(folder->size(), 3u);
  EXPECT_EQ((*folder)[0], T[0]);
  EXPECT_EQ((*folder)[1], T[1]);
  EXPECT_EQ((*folder)[2], T[2]);
}

TEST(ItkTransform, ImportInvertsTheResamplingDirection) {
  // An ITK file that resamples by translating +10 mm in x (fixed -> moving) describes a moving
  // frame whose points sit 10 mm lower in x in the fixed frame.
  const auto T = parse_itk_transform(
      "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\n"
      "Parameters: 1 0 0 0 1 0 0 0 1 10 0 0\nFixedParameters: 0 0 0\n");
  ASSERT_TRUE(T) << T.error().message;
  EXPECT_NEAR((*T)(0, 3), -10.0, 1e-12);
}

// ITK's documentation of MatrixOffsetTransformBase (Affine, Euler3D, VersorRigid3D alike): the file's
// transform maps a point x of the fixed space to M (x - c) + c + t in the moving space, with M
// row-major first in Parameters, t after it and the centre c in FixedParameters; Euler3D's angle
// about z turns x towards y (right-handed). The imported T_fixed_moving must map each moving point
// back to the fixed point it came from; a rotation imported uninverted sends it elsewhere.
TEST(ItkTransform, ARotationMeansWhatItkDocumentsItToMean) {
  const auto affine = parse_itk_transform(
      "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\n"
      "Parameters: 0 -1 0 1 0 0 0 0 1 10 0 0\nFixedParameters: 0 0 0\n");
  ASSERT_TRUE(affine) << affine.error().message;
  // Fixed (1, 0, 0) -> moving M (1, 0, 0) + t = (10, 1, 0).
  EXPECT_LT(((*affine) * Eigen::Vector4d(10, 1, 0, 1) - Eigen::Vector4d(1, 0, 0, 1)).norm(), 1e-12) << *affine;
  const auto euler = parse_itk_transform(
      "#Insight Transform File V1.0\nTransform: Euler3DTransform_double_3_3\nParameters: 0 0 1.5707963267948966 0 0 0\n"
      "FixedParameters: 5 0 0 0\n");
  ASSERT_TRUE(euler) << euler.error().message;
  // Fixed (6, 0, 0) -> moving Rz(90) (1, 0, 0) + (5, 0, 0) = (5, 1, 0); inverted it would be (4, 0, 0).
  EXPECT_LT(((*euler) * Eigen::Vector4d(5, 1, 0, 1) - Eigen::Vector4d(6, 0, 0, 1)).norm(), 1e-12) << *euler;
  // Export writes the resampling direction back: the file's parameters are M and t again.
  testing::TempDir dir;
  ASSERT_TRUE(write_itk_transform(dir / "affine.tfm", *affine));
  std::ifstream in(dir / "affine.tfm");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("Parameters: ");
  ASSERT_NE(at, std::string::npos) << text;
  std::istringstream parameters(text.substr(at + 12));
  const double expected[12] = {0, -1, 0, 1, 0, 0, 0, 0, 1, 10, 0, 0};
  for (int k = 0; k < 12; ++k) {
    double v = 0;
    parameters >> v;
    EXPECT_NEAR(v, expected[k], 1e-12) << "parameter " << k << " of\n" << text;
  }
}

TEST(ItkTransform, CentreOfRotationAndRigidTypes) {
  // 90 degrees about z around the centre (5, 0, 0): the file maps (5, 0, 0) to itself.
  const auto euler = parse_itk_transform(
      "#Insight Transform File V1.0\nTransform: Euler3DTransform_double_3_3\nParameters: 0 0 1.5707963267948966 0 0 0\n"
      "FixedParameters: 5 0 0 0\n");
  ASSERT_TRUE(euler) << euler.error().message;
  const Eigen::Vector4d centre(5, 0, 0, 1);
  EXPECT_LT(((*euler) * centre - centre).norm(), 1e-12);
  // Versor (0, 0, sin 45deg) is the same rotation.
  const auto versor = parse_itk_transform(
      "#Insight Transform File V1.0\nTransform: VersorRigid3DTransform_double_3_3\n"
      "Parameters: 0 0 0.7071067811865476 0 0 0\nFixedParameters: 5 0 0\n");
  ASSERT_TRUE(versor) << versor.error().message;
  EXPECT_LT((*versor - *euler).norm(), 1e-9);
}

TEST(ItkTransform, RoundTripsThroughAFile) {
  testing::TempDir dir;
  const Eigen::Matrix4d T = sample(1.2, {40, -25, 150});
  ASSERT_TRUE(write_itk_transform(dir / "t.tfm", T));
  const auto back = read_itk_transform(dir / "t.tfm");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_LT((*back - T).norm(), 1e-9);
  const auto via_matrices = read_matrices(dir / "t.tfm");
  ASSERT_TRUE(via_matrices);
  EXPECT_LT((via_matrices->front() - T).norm(), 1e-9);
}

TEST(ItkTransform, RefusesUnknownTypesAndTruncation) {
  EXPECT_FALSE(parse_itk_transform("#Insight Transform File V1.0\nTransform: BSplineTransform_double_3_3\nParameters: 1 2 3\n"));
  const auto truncated = parse_itk_transform("#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\n");
  ASSERT_FALSE(truncated);
  EXPECT_EQ(truncated.error().code, Errc::io);
  const auto short_params = parse_itk_transform(
      "#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0\n");
  ASSERT_FALSE(short_params);
  EXPECT_NE(short_params.error().message.find("needs 12 parameters"), std::string::npos);
  EXPECT_EQ(parse_itk_transform("Transform: x\n").error().code, Errc::io);
}

TEST(TransformJson, RoundTripsWithNames) {
  testing::TempDir dir;
  const std::vector<NamedMatrix> T{{"StylusTipToStylus", sample(0.0, {0, 0, 150})},
                                   {"ReferenceToTracker", sample(0.7, {10, 20, -1500})}};
  ASSERT_TRUE(write_transforms_json(dir / "t.json", T));
  const auto back = read_transforms_json(dir / "t.json");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[1].name, "ReferenceToTracker");
  EXPECT_LT(((*back)[1].T - T[1].T).norm(), 1e-12);
  const auto single = parse_transforms_json(R"({"name": "AToB", "matrix": [1,0,0,1, 0,1,0,2, 0,0,1,3, 0,0,0,1]})");
  ASSERT_TRUE(single);
  EXPECT_EQ(single->front().T(2, 3), 3.0);
}

TEST(TransformJson, RefusesUnknownKeysAndBadMatrices) {
  EXPECT_FALSE(parse_transforms_json(R"({"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "colour": "red"})"));
  EXPECT_FALSE(parse_transforms_json(R"({"matrix": [1,0,0,0]})"));
  EXPECT_FALSE(parse_transforms_json(R"({"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1]})"));
  EXPECT_EQ(parse_transforms_json(R"({"matrix": [1,0,)").error().code, Errc::io);
}

}  // namespace
}  // namespace ignav::io
