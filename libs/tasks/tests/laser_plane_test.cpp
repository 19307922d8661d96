// SPDX-License-Identifier: BSD-3-Clause
// ignav calibrate laser-plane in-process, on the simulated webcam and line laser: pairs of images
// of a 7x7 circle grid (laser off, laser on), named so that only natural order pairs them right;
// the camera calibrated from the same images, or read from its file; the light plane against the
// truth. Mismatched lists, laser images without a stripe, and boards all alike are refused.
#include "ignav/tasks/laser.hpp"

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../../io/tests/temp_dir.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/sim/line_laser.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::tasks {
namespace {

using io::testing::TempDir;
constexpr double kDeg = 180 / std::numbers::pi;

struct Pairs {
  TempDir dir;
  laser::Plane truth;
  sim::PinholeCamera camera = sim::PinholeCamera::webcam(1280, 720);
  std::vector<Rigid3> T_camera_board;  ///< per view, from 1
  /// `views` poses; laser images written as laser_<i>.png, boards as board_<i>.png (i from 1, so
  /// board_10 sorts after board_9 only in natural order); with `stripe` false the laser is off in both.
  void make(int views, bool stripe = true, bool alike = false) {
    // Exposed for the laser (white paper at about half range), as a laser calibration is taken.
    auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.defocus_sigma_px = 0.5, .noise_sigma = 1.5, .gain = 0.5, .seed = 3});
    ASSERT_TRUE(renderer);
    auto laser = sim::LineLaserRenderer::create(camera);
    ASSERT_TRUE(laser) << laser.error().message;
    auto sheet = sim::circle_grid_sheet(7, 7, 20, false, Rigid3::Identity());
    ASSERT_TRUE(sheet);
    // The laser 80 mm above the camera, its sheet across the image, aimed at the axis 450 mm ahead.
    truth = sim::light_plane(Eigen::Vector3d(0, -80, 0), Eigen::Vector3d(0, 80, 450), Eigen::Vector3d::UnitX());
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> tilt(-0.45, 0.45), shift(-25, 25), depth(380, 520);
    for (int i = 1; i <= views; ++i) {
      Rigid3 T = Rigid3::Identity();
      const double ax = alike ? 0.2 : tilt(rng), ay = alike ? 0.1 : tilt(rng);
      T.linear() = (Eigen::AngleAxisd(std::numbers::pi + ax, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY())).toRotationMatrix();
      T.translation() = Eigen::Vector3d(shift(rng), shift(rng) + 20, alike ? 400 + 10 * i : depth(rng));
      sim::PrintedSheet s = *sheet;
      s.T_world_sheet = T;
      T_camera_board.push_back(T);
      const auto shot = renderer->render({s}, Rigid3::Identity());
      sim::LineLaserOptions lo;
      lo.plane_camera = truth;
      lo.seed = static_cast<std::uint32_t>(i);
      auto on = stripe ? laser->render(shot.image, {s}, lo) : Result<cv::Mat>(shot.image.clone());
      ASSERT_TRUE(on) << on.error().message;
      cv::imwrite((dir.path() / ("board_" + std::to_string(i) + ".png")).string(), shot.image);
      cv::imwrite((dir.path() / ("laser_" + std::to_string(i) + ".png")).string(), *on);
    }
  }
  LaserPlaneTaskOptions options() const {
    LaserPlaneTaskOptions o;
    o.images = (dir.path() / "board_*.png").string();
    o.laser_images = (dir.path() / "laser_*.png").string();
    o.board = "circles:7x7";
    o.spacing_mm = 20;
    o.out = dir.path() / "laser.json";
    return o;
  }
};

double angle_to(const nlohmann::json& r, const laser::Plane& truth) {
  const Eigen::Vector3d n(r["plane_camera"]["normal"][0].get<double>(), r["plane_camera"]["normal"][1].get<double>(), r["plane_camera"]["normal"][2].get<double>());
  return std::acos(std::min(1.0, n.dot(truth.normal))) * kDeg;
}

TEST(LaserPlaneTask, TheSimulatedLightPlaneFromCalibratedAndGivenCameras) {
  Pairs p;
  p.make(11);
  auto r = calibrate_laser_plane_images(p.options());
  ASSERT_TRUE(r) << r.error().message;
  std::string refused;
  for (const auto& v : (*r)["views"]) refused += v["refused"].get<std::string>() + "; ";
  EXPECT_GE((*r)["views_used"].size(), 9u) << refused;
  EXPECT_NEAR((*r)["fx"].get<double>(), p.camera.fx, 0.005 * p.camera.fx);
  const double angle = angle_to(*r, p.truth), d = (*r)["plane_camera"]["d_mm"].get<double>();
  // Measured: 11 of 11 pairs, the normal 0.0014 degrees and d 0.012 mm off, RMS 0.007 mm over 2,532
  // points (with the circles' edges under the stripe refused; 0.006 degrees, 0.05 mm RMS before).
  EXPECT_LT(angle, 0.05) << refused;
  EXPECT_NEAR(d, p.truth.d_mm, 0.25);
  EXPECT_LT((*r)["plane_rms_mm"].get<double>(), 0.1);
  EXPECT_GT((*r)["stripe_points"].get<int>(), 2000);
  EXPECT_TRUE(std::filesystem::exists(p.dir.path() / "laser.json"));
  // Natural order: board_10 is paired with laser_10, the 10th pair, not the 2nd.
  EXPECT_TRUE((*r)["views"][9]["board_image"].get<std::string>().ends_with("board_10.png"));
  EXPECT_TRUE((*r)["views"][9]["laser_image"].get<std::string>().ends_with("laser_10.png"));

  // The true camera from its file: the same plane within the same bounds.
  ASSERT_TRUE(io::write_camera_intrinsics(p.dir.path() / "camera.yml", p.camera.intrinsics()));
  auto o = p.options();
  o.intrinsics = p.dir.path() / "camera.yml";
  auto given = calibrate_laser_plane_images(o);
  ASSERT_TRUE(given) << given.error().message;
  EXPECT_LT(angle_to(*given, p.truth), 0.05);
  EXPECT_NEAR((*given)["plane_camera"]["d_mm"].get<double>(), p.truth.d_mm, 0.25);
  EXPECT_EQ((*given)["camera"], o.intrinsics.string());

  // A profile from the calibration file: every point on the board the stripe fell on.
  LaserProfileOptions profile;
  profile.calibration = p.dir.path() / "laser.json";
  profile.image = p.dir.path() / "laser_3.png";
  profile.background = p.dir.path() / "board_3.png";
  profile.out = p.dir.path() / "profile.xyz";
  auto points = laser_profile(profile);
  ASSERT_TRUE(points) << points.error().message;
  EXPECT_GT((*points)["points"].get<int>(), 100);  // 150: the columns where the stripe crosses a circle's edge are refused
  EXPECT_GT((*points)["depth_mm"]["min"].get<double>(), 300);
  auto cloud = io::read_points(profile.out);
  ASSERT_TRUE(cloud) << cloud.error().message;
  const Rigid3& board = p.T_camera_board[2];
  double worst = 0;
  std::string far;
  for (const auto& q : *cloud) {
    const Eigen::Vector3d b = board.inverse() * q;
    worst = std::max(worst, std::abs(b.z()));
    if (std::abs(b.z()) > 0.3) far += fmt::format("({:.1f} {:.1f} {:.2f}) ", b.x(), b.y(), b.z());
  }
  EXPECT_LT(worst, 0.3) << "mm off the board's surface " << far;  // 0.14 measured; 3 mm at circles' edges before they were refused
}

TEST(LaserPlaneTask, ACorruptCalibrationFileIsNamed) {
  TempDir dir;
  std::ofstream(dir.path() / "bad.json") << R"({"camera": {"image_size": [640, 480], "K": [1, 0, 0], "distortion": []}, "plane_camera": {"normal": [0, 0, 1], "d_mm": 1}})";
  const auto bad = read_laser_calibration(dir.path() / "bad.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("camera.K"), std::string::npos) << bad.error().message;
  std::ofstream(dir.path() / "plane.json") << R"({"camera": {"image_size": [640, 480], "K": [500, 0, 320, 0, 500, 240, 0, 0, 1], "distortion": []}, "plane_camera": {"normal": [0, 0, 2], "d_mm": 1}})";
  const auto plane = read_laser_calibration(dir.path() / "plane.json");
  ASSERT_FALSE(plane);
  EXPECT_NE(plane.error().message.find("unit vector"), std::string::npos) << plane.error().message;
  std::ofstream(dir.path() / "text.json") << "not json";
  EXPECT_EQ(read_laser_calibration(dir.path() / "text.json").error().code, Errc::io);
  EXPECT_EQ(read_laser_calibration(dir.path() / "none.json").error().code, Errc::not_found);
}

TEST(LaserPlaneTask, MismatchedListsNoStripeAndAlikeBoardsAreRefused) {
  Pairs p;
  p.make(4, false);
  auto o = p.options();
  o.laser_images = (p.dir.path() / "laser_[123].png").string();
  const auto mismatched = calibrate_laser_plane_images(o);
  ASSERT_FALSE(mismatched);
  EXPECT_NE(mismatched.error().message.find("--images matches 4 files and --laser-images 3"), std::string::npos) << mismatched.error().message;
  const auto dark = calibrate_laser_plane_images(p.options());
  ASSERT_FALSE(dark);
  EXPECT_EQ(dark.error().code, Errc::ill_conditioned);
  EXPECT_NE(dark.error().message.find("no laser stripe"), std::string::npos) << dark.error().message;

  Pairs alike;
  alike.make(4, true, true);
  auto a = alike.options();
  ASSERT_TRUE(io::write_camera_intrinsics(alike.dir.path() / "camera.yml", alike.camera.intrinsics()));
  a.intrinsics = alike.dir.path() / "camera.yml";
  const auto parallel = calibrate_laser_plane_images(a);
  ASSERT_FALSE(parallel);
  EXPECT_NE(parallel.error().message.find("parallel"), std::string::npos) << parallel.error().message;
}

}  // namespace
}  // namespace ignav::tasks
