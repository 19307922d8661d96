// SPDX-License-Identifier: BSD-3-Clause
// Detection counts on real images with published expectations (scikit-surgeryimage test data).
#include "ignav/tracking/detection.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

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
