// SPDX-License-Identifier: BSD-3-Clause
// Detection counts on real images with published expectations (scikit-surgeryimage test data).
#include "ignav/tracking/detection.hpp"

#include <algorithm>
#include <numbers>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::tracking {
namespace {

const std::filesystem::path kImages = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "markers";

cv::Mat load(const char* name) {
  cv::Mat image = cv::imread((kImages / name).string(), cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(image.empty()) << name;
  return image;
}

TEST(MarkerDetection, FindsThePublishedArucoIds) {
  const auto markers = detect_markers(load("test-aruco.png"), "DICT_ARUCO_ORIGINAL");
  ASSERT_TRUE(markers) << markers.error().message;
  std::set<int> ids;
  for (const auto& m : *markers) ids.insert(m.id);
  EXPECT_EQ(ids, (std::set<int>{860, 759, 752, 892, 304, 996, 11, 1000, 962, 308, 109, 560}));
  // 860, 759 and 892 are top-left, to its right (+x) and below it (+y) in the image.
  const auto centre = [&](int id) {
    const auto it = std::find_if(markers->begin(), markers->end(), [id](const MarkerObservation& m) { return m.id == id; });
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : it->corners_px) c += p / 4.0;
    return c;
  };
  EXPECT_GT(centre(759).x(), centre(860).x() + 5);
  EXPECT_GT(centre(892).y(), centre(860).y() + 5);
}

TEST(MarkerDetection, TheThresholdScalesCanBeCapped) {
  // The real image blurred (sigma 2 px): its 98 px markers have soft edges that a 3 px adaptive
  // window cannot separate, while the 13 px scale finds all twelve.
  cv::Mat image;
  cv::GaussianBlur(load("test-aruco.png"), image, cv::Size(0, 0), 2.0);
  const auto detector = MarkerDetector::create("DICT_ARUCO_ORIGINAL");
  ASSERT_TRUE(detector);
  EXPECT_EQ(detector->cells_per_side(), 7);
  const auto ids = [&](int cap) {
    std::set<int> found;
    const auto markers = detector->detect(image, std::nullopt, cap);
    EXPECT_TRUE(markers);
    if (markers) {
      for (const auto& m : *markers) found.insert(m.id);
    }
    return found;
  };
  const std::set<int> all = ids(0);
  EXPECT_EQ(all.size(), 12U);
  EXPECT_EQ(ids(13), all);
  EXPECT_TRUE(ids(3).empty());
  EXPECT_EQ(detector->detect(image, std::nullopt, 2).error().code, Errc::invalid_argument);
}

TEST(CheckerboardDetection, FindsEveryInnerCorner) {
  const auto small = detect_checkerboard(load("test-chessboard-10x8.png"), 10, 8);
  ASSERT_TRUE(small) << small.error().message;
  EXPECT_EQ(small->size(), 80u);
  const auto ucl = detect_checkerboard(load("ucl-chessboard-left.png"), 13, 10);
  ASSERT_TRUE(ucl) << ucl.error().message;
  EXPECT_EQ(ucl->size(), 130u);
  const auto wrong = detect_checkerboard(load("test-chessboard-10x8.png"), 11, 8);
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().code, Errc::not_found);
}

TEST(CharucoDetection, FindsThePublishedCornerCount) {
  // SciKit-Surgery's test-charuco.png: 13x10 squares of 3 mm, 2 mm markers, DICT_4X4_250: all 108
  // corners, and the same count turned 90 and 180 degrees. (The source also asserts the corners'
  // order; with OpenCV 4.6's board layout for an even number of rows, ids 0 and 12 of this older
  // "legacy" print land between other corners, so the order is not asserted here.)
  const cv::Mat image = load("test-charuco.png");
  const CharucoBoardSpec spec{13, 10, 3.0, 2.0, "DICT_4X4_250"};
  const auto seen = detect_charuco(image, spec);
  ASSERT_TRUE(seen) << seen.error().message;
  EXPECT_EQ(seen->ids.size(), 108u);
  for (const auto turn : {cv::ROTATE_90_CLOCKWISE, cv::ROTATE_180}) {
    cv::Mat turned;
    cv::rotate(image, turned, turn);
    const auto again = detect_charuco(turned, spec);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->ids.size(), 108u);
  }
}

TEST(CircleGridDetection, PlacesEveryCentreWhereItWasRenderedInTheBoardsOrder) {
  const auto camera = sim::PinholeCamera::webcam(1280, 720);
  auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.defocus_sigma_px = 0.6, .noise_sigma = 2.0, .seed = 7});
  ASSERT_TRUE(renderer);
  for (const bool asymmetric : {false, true}) {
    const int cols = asymmetric ? 4 : 7, rows = asymmetric ? 11 : 7;
    const double spacing = asymmetric ? 12.0 : 20.0;
    for (const double tilt : {0.0, 0.5}) {
      Rigid3 T = Rigid3::Identity();
      T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + tilt, 0.15, 0.1));
      T.translation() = Eigen::Vector3d(0, 0, asymmetric ? 330 : 420);
      auto sheet = sim::circle_grid_sheet(cols, rows, spacing, asymmetric, T);
      ASSERT_TRUE(sheet) << sheet.error().message;
      const auto shot = renderer->render({*sheet}, Rigid3::Identity());
      const auto seen = detect_circle_grid(shot.image, cols, rows, asymmetric);
      ASSERT_TRUE(seen) << seen.error().message << (asymmetric ? " asymmetric" : " symmetric") << ", tilt " << tilt;
      ASSERT_EQ(seen->size(), static_cast<std::size_t>(cols * rows));
      // Every centre near a rendered one (a tilted circle's blob centre lies a little off the
      // projected centre), each rendered centre taken once.
      std::set<int> taken;
      double worst = 0;
      for (const auto& c : *seen) {
        int best = -1;
        double d = 1e9;
        for (const auto& p : shot.points)
          if ((p.pixel - c).norm() < d) d = (p.pixel - c).norm(), best = p.id;
        taken.insert(best);
        worst = std::max(worst, d);
      }
      EXPECT_EQ(taken.size(), seen->size());
      EXPECT_LT(worst, 0.25) << (asymmetric ? "asymmetric" : "symmetric") << ", tilt " << tilt;
      // The order is a rigid labelling of the board: the board points fit the detections by one
      // homography, within the lens's distortion (under 2 px; a wrong labelling is a spacing off).
      const auto board = circle_grid_points(cols, rows, spacing, asymmetric);
      std::vector<cv::Point2f> from, to;
      for (std::size_t i = 0; i < board.size(); ++i) {
        from.emplace_back(static_cast<float>(board[i].x()), static_cast<float>(board[i].y()));
        to.emplace_back(static_cast<float>((*seen)[i].x()), static_cast<float>((*seen)[i].y()));
      }
      const cv::Mat H = cv::findHomography(from, to, 0);
      std::vector<cv::Point2f> mapped;
      cv::perspectiveTransform(from, mapped, H);
      for (std::size_t i = 0; i < mapped.size(); ++i) EXPECT_LT(cv::norm(mapped[i] - to[i]), 2.0) << "circle " << i;
    }
  }
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(200));
  const auto none = detect_circle_grid(blank, 7, 7, false);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::not_found);
  EXPECT_NE(none.error().message.find("0 blobs seen"), std::string::npos) << none.error().message;
  EXPECT_EQ(detect_circle_grid(blank, 2, 7, false).error().code, Errc::invalid_argument);
  EXPECT_EQ(detect_circle_grid(cv::Mat(), 7, 7, false).error().code, Errc::invalid_argument);
  EXPECT_FALSE(sim::circle_grid_sheet(7, 7, 10, false, Rigid3::Identity(), 0.95)) << "circles that touch";
  EXPECT_EQ(circle_grid_points(4, 3, 10, true)[4], Eigen::Vector3d(10, 10, 0)) << "the second row shifted half a pitch";
}

TEST(CharucoDetection, PlacesTheCornersWhereTheyWereRendered) {
  const auto camera = sim::PinholeCamera::webcam();
  auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.defocus_sigma_px = 0.6, .noise_sigma = 2.0, .seed = 5});
  ASSERT_TRUE(renderer);
  const CharucoBoardSpec spec{7, 5, 30.0, 22.0, "DICT_4X4_50"};
  for (double shift_mm : {0.0, 150.0}) {  // whole board, then partly out of the image
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + 0.35, 0.2, 0.1));
    T.translation() = Eigen::Vector3d(shift_mm, 0, 420);
    auto sheet = sim::charuco_board_sheet(spec.squares_x, spec.squares_y, spec.square_mm, spec.marker_mm, spec.dictionary, T);
    ASSERT_TRUE(sheet) << sheet.error().message;
    const auto shot = renderer->render({*sheet}, Rigid3::Identity());
    const auto seen = detect_charuco(shot.image, spec);
    ASSERT_TRUE(seen) << seen.error().message;
    std::size_t visible = 0;
    for (const auto& p : shot.points) visible += p.visible ? 1 : 0;
    EXPECT_GE(seen->ids.size(), shift_mm == 0 ? 24u : 6u);
    EXPECT_LE(seen->ids.size(), visible);
    for (std::size_t i = 0; i < seen->ids.size(); ++i) {
      const auto& truth = shot.points[static_cast<std::size_t>(seen->ids[i])];
      ASSERT_EQ(truth.id, seen->ids[i]);
      EXPECT_LT((seen->pixels[i] - truth.pixel).norm(), 0.2) << "corner " << seen->ids[i] << ", shift " << shift_mm << " d " << (seen->pixels[i] - truth.pixel).transpose();
      // Board coordinates in OpenCV's frame: the first inner corner is one square from the top-left.
      if (seen->ids[i] == 0) {
        EXPECT_LT((seen->p_board_mm[i] - Eigen::Vector3d(30, 30, 0)).norm(), 1e-9);
      }
    }
  }
  EXPECT_FALSE(detect_charuco(cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), spec));  // nothing there: not_found
  EXPECT_EQ(detect_charuco(cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), spec).error().code, Errc::not_found);
  EXPECT_EQ(detect_charuco(cv::Mat(480, 640, CV_8UC1), CharucoBoardSpec{7, 5, 30.0, 30.0, "DICT_4X4_50"}).error().code,
            Errc::invalid_argument);  // marker as large as the square
  EXPECT_EQ(detect_charuco(cv::Mat(480, 640, CV_8UC1), CharucoBoardSpec{7, 5, 30.0, 20.0, "DICT_9X9"}).error().code,
            Errc::invalid_argument);
  EXPECT_FALSE(sim::charuco_board_sheet(20, 20, 30, 20, "DICT_4X4_50", Rigid3::Identity()));  // 200 markers > 50
}

TEST(Detection, BadInput) {
  EXPECT_EQ(detect_markers(cv::Mat(), "DICT_4X4_50").error().code, Errc::invalid_argument);
  EXPECT_EQ(detect_markers(cv::Mat(10, 10, CV_8UC1), "DICT_NOPE").error().code, Errc::invalid_argument);
  EXPECT_EQ(detect_markers(cv::Mat(10, 10, CV_32FC1), "DICT_4X4_50").error().code, Errc::invalid_argument);
  EXPECT_EQ(detect_checkerboard(cv::Mat(10, 10, CV_8UC1), 1, 5).error().code, Errc::invalid_argument);
  const auto none = detect_markers(cv::Mat(100, 100, CV_8UC1, cv::Scalar(200)), "DICT_4X4_50");
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
}

}  // namespace
}  // namespace ignav::tracking
