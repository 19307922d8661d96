// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/camera_io.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "temp_dir.hpp"

namespace ignav::io {
namespace {

CameraIntrinsics webcam() {
  CameraIntrinsics c;
  c.image_width = 640;
  c.image_height = 480;
  c.K << 554.25, 0, 320.5, 0, 553.75, 240.25, 0, 0, 1;
  c.distortion = {0.12, -0.25, 0.001, -0.0005, 0.08};
  c.rms_px = 0.31;
  return c;
}

TEST(CameraIntrinsics, RoundTripsAsYamlAndJson) {
  testing::TempDir dir;
  for (const char* name : {"camera.yml", "camera.yaml", "camera.json"}) {
    ASSERT_TRUE(write_camera_intrinsics(dir / name, webcam()));
    const auto back = read_camera_intrinsics(dir / name);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->image_width, 640);
    EXPECT_EQ(back->image_height, 480);
    EXPECT_EQ(back->K, webcam().K);
    EXPECT_EQ(back->distortion, webcam().distortion);
    ASSERT_TRUE(back->rms_px);
    EXPECT_EQ(*back->rms_px, 0.31);
  }
}

TEST(CameraIntrinsics, ReadsOpenCvsOwnLayout) {
  // As cv::FileStorage writes it: data may span lines, numbers in exponent form.
  const auto c = parse_camera_intrinsics_yaml(
      "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 720\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
      "   cols: 3\n   dt: d\n   data: [ 9.1234567890123448e+02, 0., 6.4e+02, 0.,\n       9.12e+02, 3.6e+02, 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
      "   data: [ 1.0e-01, -2.0e-01, 0., 0., 5.0e-02 ]\navg_reprojection_error: 2.5e-01\n");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->image_width, 1280);
  EXPECT_NEAR(c->K(0, 0), 912.34567890123448, 1e-12);
  EXPECT_EQ(c->K(1, 2), 360.0);
  EXPECT_EQ(c->distortion.size(), 5u);
  EXPECT_EQ(*c->rms_px, 0.25);
}

// Against OpenCV itself: what we write, cv::FileStorage reads to the same values (the layout
// ignav calibrate camera's users load in their own OpenCV code), and what cv::FileStorage writes,
// we read, in YAML and in JSON.
TEST(CameraIntrinsics, OpenCvsFileStorageReadsOursAndWeReadItsFiles) {
  testing::TempDir dir;
  const CameraIntrinsics c = webcam();
  for (const char* name : {"ours.yml", "ours.json"}) {
    ASSERT_TRUE(write_camera_intrinsics(dir / name, c));
    cv::FileStorage fs((dir / name).string(), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << name;
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 640) << name;
    EXPECT_EQ(static_cast<int>(fs["image_height"]), 480) << name;
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    ASSERT_EQ(K.rows, 3) << name;
    ASSERT_EQ(K.cols, 3) << name;
    ASSERT_EQ(K.type(), CV_64F) << name;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(K.at<double>(r, k), c.K(r, k)) << name << " K(" << r << "," << k << ")";
    ASSERT_EQ(D.total(), c.distortion.size()) << name;
    for (std::size_t i = 0; i < c.distortion.size(); ++i) EXPECT_EQ(D.at<double>(static_cast<int>(i)), c.distortion[i]) << name << " D" << i;
    EXPECT_EQ(static_cast<double>(fs["avg_reprojection_error"]), 0.31) << name;
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 912.3456789012345, 0, 641.25, 0, 910.5, 359.75, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 8) << 0.1, -0.2, 1e-3, -2e-4, 0.05, 0.01, -0.02, 0.003);
  for (const char* name : {"opencv.yml", "opencv.json"}) {
    {
      cv::FileStorage fs((dir / name).string(), cv::FileStorage::WRITE);
      fs << "image_width" << 1280 << "image_height" << 720 << "camera_matrix" << K << "distortion_coefficients" << D
         << "avg_reprojection_error" << 0.125;
    }
    const auto back = read_camera_intrinsics(dir / name);
    ASSERT_TRUE(back) << name << ": " << back.error().message;
    EXPECT_EQ(back->image_width, 1280) << name;
    EXPECT_EQ(back->image_height, 720) << name;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(back->K(r, k), K.at<double>(r, k)) << name;
    ASSERT_EQ(back->distortion.size(), 8u) << name;
    for (int i = 0; i < 8; ++i) EXPECT_EQ(back->distortion[static_cast<std::size_t>(i)], D.at<double>(i)) << name;
    ASSERT_TRUE(back->rms_px) << name;
    EXPECT_EQ(*back->rms_px, 0.125) << name;
  }
}

TEST(CameraIntrinsics, RefusesBadCameras) {
  testing::TempDir dir;
  CameraIntrinsics bad = webcam();
  bad.K(0, 0) = -1;
  EXPECT_EQ(write_camera_intrinsics(dir / "bad.yml", bad).error().code, Errc::invalid_argument);
  bad = webcam();
  bad.distortion = {1, 2, 3};
  EXPECT_NE(write_camera_intrinsics(dir / "bad.yml", bad).error().message.find("3 distortion"), std::string::npos);
  const auto no_k = parse_camera_intrinsics_yaml("%YAML:1.0\nimage_width: 640\nimage_height: 480\n");
  ASSERT_FALSE(no_k);
  EXPECT_NE(no_k.error().message.find("camera_matrix is missing"), std::string::npos);
  const auto cut = parse_camera_intrinsics_yaml(
      "%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
      "   dt: d\n   data: [ 500., 0., 320.,\n");
  ASSERT_FALSE(cut);
  EXPECT_EQ(cut.error().code, Errc::io);
  const auto nan = parse_camera_intrinsics_yaml(
      "%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
      "   dt: d\n   data: [ 500., 0., nan, 0., 500., 240., 0., 0., 1. ]\n");
  EXPECT_FALSE(nan);
  EXPECT_EQ(parse_camera_intrinsics_yaml("image_width: 1\n").error().code, Errc::io);
  testing::write_text(dir / "c.json", R"({"image_width": 640, "image_height": 480, "camera_matrix": {"rows": 3, "cols": 3, "data": [1,2]}})");
  EXPECT_EQ(read_camera_intrinsics(dir / "c.json").error().code, Errc::invalid_argument);
}

}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

// The sweep's intrinsics without distortion_coefficients read with exit 0, and `track` then
// aborted inside OpenCV's reshape: refused where the file is read, saying what to write.
TEST(CameraIntrinsics, RefusesAFileWithoutDistortion) {
  const std::string head =
      "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n";
  const auto none = parse_camera_intrinsics_yaml(head);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("distortion_coefficients is missing"), std::string::npos) << none.error().message;
  const auto empty = parse_camera_intrinsics_yaml(head + "distortion_coefficients: !!opencv-matrix\n   rows: 0\n   cols: 0\n   dt: d\n   data: [ ]\n");
  ASSERT_FALSE(empty);
  const auto zeros = parse_camera_intrinsics_yaml(head + "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n");
  ASSERT_TRUE(zeros) << zeros.error().message;
  testing::TempDir dir;
  testing::write_text(dir / "c.json", R"({"image_width": 640, "image_height": 480, "camera_matrix": {"rows": 3, "cols": 3, "dt": "d", "data": [500, 0, 320, 0, 500, 240, 0, 0, 1]}})");
  EXPECT_FALSE(read_camera_intrinsics(dir / "c.json"));
}

}  // namespace
}  // namespace ignav::io
