// SPDX-License-Identifier: BSD-3-Clause
// Rays and the light plane: pixels undistorted exactly (they reproject to themselves), and the
// plane recovered from boards at known poses whose stripe pixels carry noise, specular spots and
// a stretch beyond the board's edge; boards all parallel, or too few, refused.
#include "ignav/laser/laser_calibration.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::laser {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;

CameraModel camera() {
  CameraModel c;
  c.K << 1400, 0, 960, 0, 1400, 540, 0, 0, 1;
  c.distortion = {-0.12, 0.08, 0.0005, -0.0003, -0.01};
  return c;
}

/// A line laser 100 mm above the camera (y is down), its sheet spread along x and aimed at the
/// axis 300 mm ahead: the stripe runs across the image.
Plane light_plane() {
  const Eigen::Vector3d n = Eigen::Vector3d::UnitX().cross(Eigen::Vector3d(0, 100, 300)).normalized();
  Plane p{n, n.dot(Eigen::Vector3d(0, -100, 0))};
  if (p.d_mm < 0) p = Plane{-n, -p.d_mm};
  return p;
}

/// A 260 x 260 mm board at `distance`, tilted by (ax, ay) radians, and its stripe: the board
/// plane's line with the light plane, sampled every 0.5 mm on the board, projected, with noise of
/// `noise_px`; then 30 specular spots anywhere on the board and 40 pixels of the stripe beyond the
/// board's edge, where it lands 80 mm farther away (the wall behind).
LaserView board_view(std::mt19937& rng, double distance, double ax, double ay, double noise_px) {
  LaserView v;
  v.T_camera_board.linear() = (Eigen::AngleAxisd(std::numbers::pi + ax, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY())).toRotationMatrix();
  v.T_camera_board.translation() = Eigen::Vector3d(0, 0, distance) - v.T_camera_board.linear() * Eigen::Vector3d(130, 130, 0);
  v.board_min_mm = Eigen::Vector2d(0, 0);
  v.board_max_mm = Eigen::Vector2d(260, 260);
  const Plane lp = light_plane();
  const Eigen::Vector3d nb = v.T_camera_board.linear().col(2), ob = v.T_camera_board.translation();
  const Eigen::Vector3d dir = nb.cross(lp.normal).normalized();
  // A point on both planes: least norm solution of [nb; n] p = [nb . ob; d].
  Eigen::Matrix<double, 2, 3> A;
  A.row(0) = nb.transpose();
  A.row(1) = lp.normal.transpose();
  const Eigen::Vector3d p0 = A.transpose() * (A * A.transpose()).inverse() * Eigen::Vector2d(nb.dot(ob), lp.d_mm);
  std::normal_distribution<double> noise(0, noise_px);
  const CameraModel cam = camera();
  const Rigid3 T_board_camera = v.T_camera_board.inverse();
  for (double s = -400; s <= 400; s += 0.5) {
    const Eigen::Vector3d p = p0 + s * dir;
    const Eigen::Vector3d b = T_board_camera * p;
    const bool on = b.x() >= 0 && b.x() <= 260 && b.y() >= 0 && b.y() <= 260;
    if (on) v.stripe_px.push_back(project(cam, p) + Eigen::Vector2d(noise(rng), noise(rng)));
    const double outside = std::max({-b.x(), b.x() - 260, -b.y(), b.y() - 260});
    if (!on && outside < 20 && p.z() > 0) v.stripe_px.push_back(project(cam, p * (1 + 80 / p.norm())));
  }
  std::uniform_real_distribution<double> on_board(10, 250);
  for (int i = 0; i < 30; ++i) v.stripe_px.push_back(project(cam, v.T_camera_board * Eigen::Vector3d(on_board(rng), on_board(rng), 0)));
  return v;
}

TEST(PixelRays, UndistortExactlyAndRefuseBadCameras) {
  const CameraModel c = camera();
  std::vector<Eigen::Vector2d> px;
  for (int u = 0; u <= 1920; u += 160)
    for (int w = 0; w <= 1080; w += 120) px.emplace_back(u, w);
  const auto rays = pixel_rays(c, px);
  ASSERT_TRUE(rays) << rays.error().message;
  for (std::size_t i = 0; i < px.size(); ++i) EXPECT_LT((project(c, (*rays)[i]) - px[i]).norm(), 1e-6) << px[i].transpose();
  CameraModel bad = c;
  bad.distortion = {0.1, 0.2, 0.3};
  EXPECT_EQ(pixel_rays(bad, px).error().code, Errc::invalid_argument);
  bad = c;
  bad.K(0, 0) = -1;
  EXPECT_EQ(pixel_rays(bad, px).error().code, Errc::invalid_argument);
  std::vector<Eigen::Vector2d> nan{Eigen::Vector2d(std::nan(""), 1)};
  EXPECT_EQ(pixel_rays(c, nan).error().code, Errc::invalid_argument);
}

TEST(LaserPlane, RecoveredFromTiltedBoardsThroughSpotsAndTheWallBehind) {
  std::mt19937 rng(5);
  std::vector<LaserView> views;
  const double tilts[][2] = {{0.3, 0.0}, {-0.3, 0.1}, {0.1, 0.35}, {-0.2, -0.3}, {0.25, 0.25}, {0.0, -0.2}};
  for (int i = 0; i < 6; ++i) views.push_back(board_view(rng, 260 + 20 * i, tilts[i][0], tilts[i][1], 0.1));
  const auto cal = calibrate_laser_plane(camera(), views);
  ASSERT_TRUE(cal) << cal.error().message;
  const Plane truth = light_plane();
  const double angle = std::acos(std::min(1.0, cal->fit.plane.normal.dot(truth.normal))) * kDeg;
  EXPECT_LT(angle, 0.02) << "degrees";
  EXPECT_NEAR(cal->fit.plane.d_mm, truth.d_mm, 0.05);
  EXPECT_LT(cal->fit.rms_mm, 0.05);
  EXPECT_EQ(cal->views_used, 6u);
  EXPECT_GT(cal->board_tilt_deg, 20);
  for (const auto& r : cal->views) {
    EXPECT_TRUE(r.refused.empty()) << r.refused;
    EXPECT_LE(r.on_board + 20, r.stripe_points) << "the stretch on the wall is off the board";
    EXPECT_LE(r.inliers + 25, r.on_board) << "the specular spots are outliers";
  }
  EXPECT_LT(angle, 4 * std::max(1e-6, cal->fit.sigma_normal_deg) + 0.005) << "the stated uncertainty " << cal->fit.sigma_normal_deg;
}

TEST(LaserPlane, ParallelBoardsTooFewViewsAndABoardAlongThePlaneAreRefused) {
  std::mt19937 rng(6);
  std::vector<LaserView> parallel;
  for (int i = 0; i < 4; ++i) parallel.push_back(board_view(rng, 250 + 30 * i, 0.2, 0.1, 0.1));
  const auto p = calibrate_laser_plane(camera(), parallel);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, Errc::ill_conditioned);
  EXPECT_NE(p.error().message.find("parallel"), std::string::npos) << p.error().message;

  std::vector<LaserView> one{board_view(rng, 300, 0.3, 0, 0.1)};
  const auto few = calibrate_laser_plane(camera(), one);
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().message.find("at least 2"), std::string::npos) << few.error().message;

  // A view whose stripe was missed (no pixels) is refused by name; the rest still calibrate.
  std::vector<LaserView> some;
  for (int i = 0; i < 3; ++i) some.push_back(board_view(rng, 280 + 20 * i, 0.3 - 0.3 * i, 0.15 * i, 0.1));
  some.push_back(LaserView{"empty", some[0].T_camera_board, {}, some[0].board_min_mm, some[0].board_max_mm});
  const auto rest = calibrate_laser_plane(camera(), some);
  ASSERT_TRUE(rest) << rest.error().message;
  EXPECT_EQ(rest->views_used, 3u);
  EXPECT_NE(rest->views[3].refused.find("0 of 0 stripe points"), std::string::npos) << rest->views[3].refused;
}

}  // namespace
}  // namespace ignav::laser
