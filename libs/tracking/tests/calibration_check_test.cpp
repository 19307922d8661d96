// SPDX-License-Identifier: BSD-3-Clause
// The calibration check against the simulated webcam: the true intrinsics pass, wrong ones fail.
#include "ignav/tracking/calibration_check.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::tracking {
namespace {

/// Views of the check pattern spread over the image at 15-40 degrees of tilt.
std::vector<cv::Mat> views_of(const tracking::CheckPattern& pattern, const sim::PinholeCamera& camera) {
  auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.defocus_sigma_px = 0.7, .noise_sigma = 2.0, .seed = 9});
  std::vector<cv::Mat> images;
  const std::array<Eigen::Vector3d, 6> where{Eigen::Vector3d(-90, -60, 420), Eigen::Vector3d(90, -60, 450), Eigen::Vector3d(0, 0, 380),
                                             Eigen::Vector3d(-90, 70, 430), Eigen::Vector3d(90, 70, 400), Eigen::Vector3d(0, 40, 500)};
  for (std::size_t i = 0; i < where.size(); ++i) {
    Rigid3 T = Rigid3::Identity();
    const double tilt = (15.0 + 5.0 * static_cast<double>(i)) * std::numbers::pi / 180;
    T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + tilt, 0.3 * std::sin(static_cast<double>(i)), 0.2 * static_cast<double>(i) - 0.5));
    T.translation() = where[i];
    auto sheet = sim::check_pattern_sheet(pattern, T);
    EXPECT_TRUE(sheet) << sheet.error().message;
    images.push_back(renderer->render({*sheet}, Rigid3::Identity()).image);
  }
  return images;
}

Result<CheckSummary> check_with(const io::CameraIntrinsics& intrinsics, const std::vector<cv::Mat>& images, const tracking::CheckPattern& p) {
  std::vector<CheckView> views;
  for (const auto& image : images) {
    auto v = check_view(image, intrinsics, p);
    if (!v) return std::unexpected(v.error());
    views.push_back(*v);
  }
  return summarize_check(views, {});
}

TEST(CalibrationCheck, TheTrueCalibrationPassesAndWrongOnesFail) {
  const tracking::CheckPattern pattern;
  const auto camera = sim::PinholeCamera::webcam();
  const auto images = views_of(pattern, camera);
  const auto good = check_with(camera.intrinsics(), images, pattern);
  ASSERT_TRUE(good) << good.error().message;
  std::printf("true: %.3f mm %.3f deg (max %.3f mm %.3f deg)\n", good->median_distance_error_mm, good->median_angle_error_deg,
              good->max_distance_error_mm, good->max_angle_error_deg);
  EXPECT_TRUE(good->pass);
  EXPECT_TRUE(good->advice.empty());

  struct Wrong {
    const char* what;
    io::CameraIntrinsics intrinsics;
  };
  std::vector<Wrong> wrong;
  auto no_distortion = camera.intrinsics();
  for (auto& k : no_distortion.distortion) k = 0;
  wrong.push_back({"distortion ignored", no_distortion});
  auto long_focal = camera.intrinsics();
  long_focal.K(0, 0) *= 1.08;
  long_focal.K(1, 1) *= 1.08;
  wrong.push_back({"focal length 8 % long", long_focal});
  auto shifted = camera.intrinsics();
  shifted.K(0, 2) += 25;
  wrong.push_back({"principal point 25 px off", shifted});
  for (const auto& w : wrong) {
    const auto bad = check_with(w.intrinsics, images, pattern);
    ASSERT_TRUE(bad) << bad.error().message;
    std::printf("%s: %.3f mm %.3f deg\n", w.what, bad->median_distance_error_mm, bad->median_angle_error_deg);
    EXPECT_FALSE(bad->pass) << w.what;
    EXPECT_NE(bad->advice.find("recalibrate"), std::string::npos);
  }
}

TEST(CalibrationCheck, BadInput) {
  const tracking::CheckPattern pattern;
  const auto camera = sim::PinholeCamera::webcam();
  EXPECT_EQ(check_view(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), camera.intrinsics(), pattern).error().code, Errc::not_found);
  EXPECT_EQ(check_view(cv::Mat(100, 100, CV_8UC1, cv::Scalar(128)), camera.intrinsics(), pattern).error().code, Errc::invalid_argument);
  EXPECT_FALSE(summarize_check({}, {}));
  tracking::CheckPattern same = pattern;
  same.id_b = same.id_a;
  EXPECT_FALSE(sim::check_pattern_sheet(same, Rigid3::Identity()));
  tracking::CheckPattern close = pattern;
  close.distance_mm = 30;
  EXPECT_FALSE(sim::check_pattern_sheet(close, Rigid3::Identity()));
}

}  // namespace
}  // namespace ignav::tracking
