// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_camera.hpp"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

constexpr unsigned kSeed = 99;

/// A sheet facing the camera at distance z_mm, tilted about its x axis.
Rigid3 facing(double z_mm, double tilt_rad, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  Rigid3 T = Rigid3::Identity();
  // Sheet z (out of the paper) points back at the camera: camera z forward, so rotate pi about x.
  T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0)) * so3_exp(Eigen::Vector3d(tilt_rad, 0, 0));
  T.translation() = Eigen::Vector3d(0, 0, z_mm) + offset;
  return T;
}

TEST(PinholeCamera, ProjectionMatchesOpenCv) {
  const PinholeCamera camera = PinholeCamera::webcam(640, 480);
  EXPECT_NEAR(2 * std::atan(320.0 / camera.fx) * 180 / std::numbers::pi, 60.0, 1e-9);
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> xy(-300, 300), z(200, 1500);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) points.emplace_back(xy(rng), xy(rng) * 0.7, z(rng));
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera.K(), camera.D(), expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d p = camera.project({points[i].x, points[i].y, points[i].z});
    EXPECT_NEAR(p.x(), expected[i].x, 1e-9);
    EXPECT_NEAR(p.y(), expected[i].y, 1e-9);
  }
}

struct MarkerCase {
  double z_mm;
  double tilt_deg;
};

class RenderedMarkers : public ::testing::TestWithParam<MarkerCase> {};

TEST_P(RenderedMarkers, OpenCvFindsTheCornersWhereTheTruthSaysTheyAre) {
  const auto [z_mm, tilt_deg] = GetParam();
  auto renderer = CameraRenderer::create(PinholeCamera::webcam(), RenderOptions{.noise_sigma = 2.0, .seed = kSeed});
  ASSERT_TRUE(renderer);
  std::vector<PrintedSheet> sheets;
  for (int id : {3, 17}) {
    auto sheet = aruco_marker_sheet("DICT_4X4_50", id, 50.0,
                                    facing(z_mm, tilt_deg * std::numbers::pi / 180, Eigen::Vector3d(id == 3 ? -45 : 45, 10, 0)));
    ASSERT_TRUE(sheet) << sheet.error().message;
    sheets.push_back(*sheet);
  }
  const RenderedImage shot = renderer->render(sheets, Rigid3::Identity());
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  // The refinement window must stay inside one marker cell: about a quarter of a cell, at least 2 px.
  const double cell_px = 50.0 / 6.0 * PinholeCamera::webcam().fx / z_mm * std::cos(tilt_deg * std::numbers::pi / 180);
  params->cornerRefinementWinSize = std::max(2, static_cast<int>(cell_px / 4));
  cv::aruco::detectMarkers(shot.image, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids, params);
  ASSERT_EQ(ids.size(), 2u) << "at " << z_mm << " mm, " << tilt_deg << " deg";
  double worst = 0;
  for (std::size_t m = 0; m < ids.size(); ++m) {
    for (int k = 0; k < 4; ++k) {
      const auto truth = std::find_if(shot.points.begin(), shot.points.end(), [&](const RenderedPoint& p) { return p.id == ids[m] * 4 + k; });
      ASSERT_NE(truth, shot.points.end());
      EXPECT_TRUE(truth->visible);
      worst = std::max(worst, (Eigen::Vector2d(corners[m][static_cast<std::size_t>(k)].x, corners[m][static_cast<std::size_t>(k)].y) - truth->pixel).norm());
    }
  }
  // Sub-pixel refinement on an anti-aliased, noisy image: a sweep of these poses gave at most 0.25 px.
  EXPECT_LT(worst, 0.4) << "at " << z_mm << " mm, " << tilt_deg << " deg";
}

INSTANTIATE_TEST_SUITE_P(DistanceAndTilt, RenderedMarkers,
                         ::testing::Values(MarkerCase{300, 0}, MarkerCase{500, 30}, MarkerCase{700, 50}, MarkerCase{1000, 10}));

TEST(RenderedCheckerboard, CornersMatchTheTruth) {
  auto renderer = CameraRenderer::create(PinholeCamera::webcam(), RenderOptions{.seed = kSeed});
  ASSERT_TRUE(renderer);
  auto board = checkerboard_sheet(9, 6, 25.0, facing(600, 0.4));
  ASSERT_TRUE(board);
  Rigid3 T = board->T_world_sheet;
  T.linear() = T.linear() * so3_exp(Eigen::Vector3d(0, 0.3, 0.1));
  board->T_world_sheet = T;
  const RenderedImage shot = renderer->render({*board}, Rigid3::Identity());
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCorners(shot.image, cv::Size(9, 6), found));
  cv::cornerSubPix(shot.image, found, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  ASSERT_EQ(found.size(), 54u);
  double worst = 0;
  for (const auto& f : found) {
    double best = 1e9;
    for (const auto& p : shot.points) best = std::min(best, (p.pixel - Eigen::Vector2d(f.x, f.y)).norm());
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, 0.25);
}

// The calibration protocol's board poses: facing the camera, within the spread asked for, the
// same sequence from the same seed, and most of them keeping the whole board in the image.
TEST(BoardPoses, FaceTheCameraWithinTheirSpreadAndRepeatFromASeed) {
  const PinholeCamera camera = PinholeCamera::webcam();
  auto renderer = CameraRenderer::create(camera, RenderOptions{.seed = kSeed});
  ASSERT_TRUE(renderer);
  auto board = checkerboard_sheet(9, 6, 25.0, Rigid3::Identity());
  ASSERT_TRUE(board);
  const BoardPoseSpread spread;
  const double middle = camera.fx * board->width_mm / (spread.fill * camera.width);
  std::mt19937 a(7), b(7), c(8);
  int inside = 0;
  for (int i = 0; i < 30; ++i) {
    const Rigid3 T = sample_board_pose(camera, board->width_mm, spread, a);
    EXPECT_TRUE(T.isApprox(sample_board_pose(camera, board->width_mm, spread, b))) << "draw " << i;
    EXPECT_FALSE(T.isApprox(sample_board_pose(camera, board->width_mm, spread, c))) << "draw " << i;
    // The sheet's normal (its z) points back at the lens, within the tilt.
    EXPECT_LT(T.linear().col(2).z(), -std::cos(0.75 * spread.tilt)) << "draw " << i;
    const double z = T.translation().z();
    EXPECT_GE(z, middle * (1 - spread.depth / 2) - 1e-9);
    EXPECT_LE(z, middle * (1 + spread.depth / 2) + 1e-9);
    EXPECT_LE(std::abs(T.translation().x() / z * camera.fx), spread.across / 2 * camera.width + 1e-9);
    PrintedSheet sheet = *board;
    sheet.T_world_sheet = T;
    inside += all_points_inside(renderer->render({sheet}, Rigid3::Identity()), camera) ? 1 : 0;
  }
  EXPECT_GT(inside, 5) << "a protocol that mostly leaves the image would never finish";
  EXPECT_LT(inside, 30) << "the spread reaches the image's edges";
  std::printf("%d of 30 poses keep the board in the image\n", inside);
}

TEST(BoardPoses, AViewIsDrawnAgainUntilTheBoardLiesInsideTheImage) {
  const PinholeCamera camera = PinholeCamera::webcam(640, 480);
  auto renderer = CameraRenderer::create(camera, RenderOptions{.supersampling = 1});
  ASSERT_TRUE(renderer);
  const auto board = checkerboard_sheet(9, 6, 25.0, Rigid3::Identity());
  ASSERT_TRUE(board);
  std::mt19937 rng(3);
  int redrawn = 0;
  for (int i = 0; i < 8; ++i) {
    const auto view = render_board_view(*renderer, camera, *board, BoardPoseSpread{}, rng);
    ASSERT_TRUE(view) << view.error().message;
    EXPECT_TRUE(all_points_inside(view->shot, camera));
    EXPECT_EQ(view->shot.points.size(), 54U);
    redrawn += view->poses_drawn - 1;
  }
  EXPECT_GT(redrawn, 0) << "the default spread sometimes puts a corner outside, and those poses are drawn again";
  // A board far wider than the view never fits: a clear refusal, not an endless loop.
  const auto huge = checkerboard_sheet(9, 6, 400.0, Rigid3::Identity());
  ASSERT_TRUE(huge);
  BoardPoseSpread close = BoardPoseSpread{};
  close.fill = 3.0;
  const auto none = render_board_view(*renderer, camera, *huge, close, rng, 20);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::invalid_argument);
  EXPECT_NE(none.error().message.find("20 poses"), std::string::npos) << none.error().message;
}

TEST(CameraRenderer, MotionBlurSmearsAndNoiseHasItsSigma) {
  auto sharp = CameraRenderer::create(PinholeCamera::webcam(), RenderOptions{.noise_sigma = 0.0, .seed = kSeed});
  ASSERT_TRUE(sharp);
  auto marker = aruco_marker_sheet("DICT_4X4_50", 5, 60.0, facing(400, 0.0));
  ASSERT_TRUE(marker);
  Rigid3 moved = Rigid3::Identity();
  moved.translation() = Eigen::Vector3d(15, 0, 0);  // 15 mm at 400 mm: about 20 px of smear
  const cv::Mat still = sharp->render({*marker}, Rigid3::Identity()).image;
  const cv::Mat blurred = sharp->render({*marker}, Rigid3::Identity(), moved).image;
  const auto gradient_energy = [](const cv::Mat& im) {
    cv::Mat gx;
    cv::Sobel(im, gx, CV_32F, 1, 0);
    return cv::norm(gx);
  };
  EXPECT_LT(gradient_energy(blurred), 0.6 * gradient_energy(still));

  auto noisy = CameraRenderer::create(PinholeCamera::webcam(), RenderOptions{.noise_sigma = 4.0, .seed = kSeed});
  ASSERT_TRUE(noisy);
  const cv::Mat n = noisy->render({*marker}, Rigid3::Identity()).image;
  cv::Mat diff;
  cv::Mat(n(cv::Rect(0, 0, 100, 100))).convertTo(diff, CV_32F);
  cv::Mat base;
  cv::Mat(still(cv::Rect(0, 0, 100, 100))).convertTo(base, CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff - base, mean, sd);
  EXPECT_NEAR(sd[0], 4.0, 0.4);  // rounding to 8 bits adds 1/12 grey level^2
}

TEST(CameraRenderer, BadInput) {
  PinholeCamera c = PinholeCamera::webcam();
  c.fx = 0;
  EXPECT_FALSE(CameraRenderer::create(c));
  EXPECT_FALSE(CameraRenderer::create(PinholeCamera::webcam(), RenderOptions{.supersampling = 0}));
  EXPECT_FALSE(aruco_marker_sheet("DICT_9X9", 1, 50, Rigid3::Identity()));
  EXPECT_FALSE(aruco_marker_sheet("DICT_4X4_50", 50, 50, Rigid3::Identity()));
  EXPECT_FALSE(aruco_marker_sheet("DICT_4X4_50", 1, 0, Rigid3::Identity()));
  EXPECT_FALSE(checkerboard_sheet(1, 5, 20, Rigid3::Identity()));
}

}  // namespace
}  // namespace ignav::sim
