// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/calibration/camera_calibration.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {
namespace {

constexpr unsigned kSeed = 31;

std::vector<double> numbers_in(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<double> out;
  for (double v; in >> v;) out.push_back(v);
  return out;
}

TEST(CameraCalibration, ReproducesTheStoredBardWebcamCalibration) {
  // 12 views of a 14 x 10 grid (6 mm) from a 640 x 480 laptop webcam, with the source's stored result.
  const std::filesystem::path dir = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "bard_calibration";
  std::vector<CalibrationView> views;
  for (int v = 0; v < 12; ++v) {
    const auto object = numbers_in(dir / fmt::format("calib.object_points.{}.txt", v));
    const auto image = numbers_in(dir / fmt::format("calib.image_points.{}.txt", v));
    ASSERT_EQ(object.size(), 420u);
    ASSERT_EQ(image.size(), 280u);
    CalibrationView view{fmt::format("view {}", v), {}, {}};
    for (std::size_t i = 0; i < 140; ++i) {
      view.p_board_mm.emplace_back(object[3 * i], object[3 * i + 1], object[3 * i + 2]);
      view.pixels.emplace_back(image[2 * i], image[2 * i + 1]);
    }
    views.push_back(std::move(view));
  }
  const auto c = calibrate_camera(views, 640, 480);
  ASSERT_TRUE(c) << c.error().message;
  const std::vector<double> K = numbers_in(dir / "calib.intrinsics.txt");
  const std::vector<double> D = numbers_in(dir / "calib.distortion.txt");
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(c->K(i / 3, i % 3), K[static_cast<std::size_t>(i)], 1e-5 * std::max(1.0, std::abs(K[static_cast<std::size_t>(i)])));
  ASSERT_EQ(c->distortion.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(c->distortion[static_cast<std::size_t>(i)], D[static_cast<std::size_t>(i)], 1e-5);
  EXPECT_NEAR(c->rms_px, 1.41131, 1e-5);
  EXPECT_EQ(c->view_rms_px.size(), 12u);
}

/// 15 noisy views of a 9 x 6 board (25 mm) seen by a known 1280 x 720 camera, spread over the whole
/// image as a calibration protocol asks (views with a corner outside the image are skipped, as a
/// detector would).
std::vector<CalibrationView> synthetic_views(unsigned seed, const cv::Mat& K, const std::vector<double>& D, double noise_px) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<CalibrationView> views;
  for (int attempt = 0; views.size() < 15 && attempt < 500; ++attempt) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)));
    const double z = 450 + 250 * (u(rng) + 0.5);
    // The board's centre (100, 62.5) lands anywhere in the central 80 % of the image.
    T.translation() = z * Eigen::Vector3d(1.3 * u(rng), 0.75 * u(rng), 1.0) - T.linear() * Eigen::Vector3d(100, 62.5, 0);
    const int v = static_cast<int>(views.size());
    CalibrationView view{fmt::format("view {}", v), {}, {}};
    std::vector<cv::Point3d> object;
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 9; ++c) {
        view.p_board_mm.emplace_back(25.0 * c, 25.0 * r, 0.0);
        const Eigen::Vector3d p = T * view.p_board_mm.back();
        object.emplace_back(p.x(), p.y(), p.z());
      }
    }
    std::vector<cv::Point2d> image;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, image);
    const bool inside = std::all_of(image.begin(), image.end(), [](const cv::Point2d& p) {
      return p.x > 5 && p.y > 5 && p.x < 1275 && p.y < 715;
    });
    if (!inside) continue;
    for (const auto& p : image) view.pixels.emplace_back(p.x + noise(rng), p.y + noise(rng));
    views.push_back(std::move(view));
  }
  EXPECT_EQ(views.size(), 15u);
  return views;
}

TEST(CameraCalibration, RecoversASyntheticCameraWithinItsOwnUncertainty) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 812.5, 0, 639.0, 0, 810.0, 361.5, 0, 0, 1);
  const std::vector<double> D{-0.12, 0.05, 0.0008, -0.0004, 0.0};
  const std::array<double, 4> truth{812.5, 810.0, 639.0, 361.5};
  // A sweep of seeds: 0.2 px of noise per axis is 0.28 px of 2D RMS; every intrinsic lands within
  // 3.5 of its reported sigmas (a 10-seed sweep saw at most 2.6).
  for (unsigned seed = kSeed; seed < kSeed + 10; ++seed) {
    const auto c = calibrate_camera(synthetic_views(seed, K, D, 0.2), 1280, 720);
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_NEAR(c->rms_px, 0.2 * std::sqrt(2.0), 0.02) << "seed " << seed;
    const std::array<double, 4> found{c->K(0, 0), c->K(1, 1), c->K(0, 2), c->K(1, 2)};
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT(std::abs(found[i] - truth[i]), 3.5 * c->sigma_fx_fy_cx_cy_px(i)) << "seed " << seed << " intrinsic " << i;
      EXPECT_LT(c->sigma_fx_fy_cx_cy_px(i), 5.0) << "seed " << seed;
    }
    // Distortion terms trade off against each other (and the principal point against the views'
    // rotations); what matters is where the lens model sends a ray. Through the true focal length,
    // the estimated and true distortion move rays alike over the image (out to the corners).
    std::vector<cv::Point3d> rays;
    for (double x = -0.7; x <= 0.7; x += 0.1) {
      for (double y = -0.4; y <= 0.4; y += 0.05) rays.emplace_back(x, y, 1.0);
    }
    const cv::Mat f = (cv::Mat_<double>(3, 3) << 812.5, 0, 0, 0, 810.0, 0, 0, 0, 1);
    std::vector<cv::Point2d> a, b;
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), f, D, a);
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), f, c->distortion, b);
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, cv::norm(a[i] - b[i]));
    // A 10-seed sweep: at most 1.8 px at the image corners, where the views are sparsest.
    EXPECT_LT(worst, 2.5) << "seed " << seed;
  }
}

TEST(CameraCalibration, BadInput) {
  CalibrationView good{"a", {}, {}};
  for (int i = 0; i < 10; ++i) {
    good.p_board_mm.emplace_back(i * 10.0, (i % 3) * 10.0, 0.0);
    good.pixels.emplace_back(100.0 + i, 100.0 + i % 3);
  }
  const std::vector<CalibrationView> two{good, good};
  EXPECT_NE(calibrate_camera(two, 640, 480).error().message.find("at least 3 views, got 2"), std::string::npos);
  std::vector<CalibrationView> mismatched{good, good, good};
  mismatched[1].pixels.pop_back();
  EXPECT_EQ(calibrate_camera(mismatched, 640, 480).error().code, Errc::invalid_argument);
  std::vector<CalibrationView> nan{good, good, good};
  nan[2].pixels[3].x() = std::nan("");
  EXPECT_NE(calibrate_camera(nan, 640, 480).error().message.find("NaN"), std::string::npos);
  std::vector<CalibrationView> bent{good, good, good};
  bent[0].p_board_mm[0].z() = 2.0;
  EXPECT_NE(calibrate_camera(bent, 640, 480).error().message.find("planar"), std::string::npos);
  EXPECT_FALSE(calibrate_camera(std::vector<CalibrationView>{good, good, good}, 0, 480));
}

}  // namespace
}  // namespace ignav::calibration
