// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/camera_tracker.hpp"

#include <filesystem>
#include <thread>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "ignav/core/rigid.hpp"

namespace ignav::tracking {
namespace {

using std::chrono::milliseconds;

std::vector<io::ToolDefinition> tools() {
  Rigid3 beside = Rigid3::Identity();
  beside.translation() = Eigen::Vector3d(60, 0, 0);
  return {io::ToolDefinition{"Reference", "DICT_4X4_50", {io::MarkerDefinition{1, 60.0, Rigid3::Identity()}}, std::nullopt},
          io::ToolDefinition{"Stylus", "DICT_4X4_50", {io::MarkerDefinition{5, 40.0, Rigid3::Identity()}, io::MarkerDefinition{6, 40.0, beside}},
                             Eigen::Vector3d(0, -120, 0)}};
}

TEST(CameraTracker, TracksTheSimulatedSceneRelativeToTheReference) {
  const auto camera = sim::PinholeCamera::webcam();
  SimulatedSceneOptions scene_options;
  scene_options.reference = "Reference";
  auto source = SimulatedCameraSource::create(camera, tools(), scene_options);
  ASSERT_TRUE(source) << source.error().message;
  SimulatedCameraSource* scene = source->get();
  MarkerTrackerOptions options;
  options.reference = "Reference";
  auto marker_tracker = MarkerTracker::create(tools(), camera.intrinsics(), options);
  ASSERT_TRUE(marker_tracker);
  CameraTracker tracker(std::move(*source), std::move(*marker_tracker));
  EXPECT_FALSE(tracker.next_frame(milliseconds(0)));  // lifecycle: not connected
  ASSERT_TRUE(tracker.connect());
  ASSERT_TRUE(tracker.start_tracking());
  double worst_mm = 0, worst_rad = 0;
  for (int i = 0; i < 40; ++i) {
    const auto frame = tracker.next_frame(milliseconds(100));
    ASSERT_TRUE(frame) << frame.error().message;
    ASSERT_EQ(frame->tracker.name, "Reference");
    ASSERT_EQ(frame->tools.size(), 1u);
    ASSERT_EQ(frame->tools[0].status, ToolStatus::ok) << "frame " << i;
    const Rigid3 truth = scene->truth()[0].inverse() * scene->truth()[1];
    worst_mm = std::max(worst_mm, translation_distance_mm(frame->tools[0].T_tracker_tool, truth));
    worst_rad = std::max(worst_rad, rotation_angle_rad(frame->tools[0].T_tracker_tool, truth));
  }
  // 40 frames of a swaying two-marker pointer beside a 60 mm reference, 400-480 mm away.
  EXPECT_LT(worst_mm, 3.0);
  EXPECT_LT(worst_rad, 0.035);
}

// A slow reader does not slow the scene: a live camera drops the frames nobody took, and the
// scripted motions keep the wall clock's time.
TEST(CameraTracker, ASlowReaderMakesTheSimulatedWebcamDropFrames) {
  const sim::PinholeCamera camera = sim::PinholeCamera::webcam(320, 240);
  SimulatedSceneOptions options;
  options.realtime = true;
  options.rate_hz = 30.0;
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0));
  T.translation() = Eigen::Vector3d(0, 0, 400);
  options.motions["Stylus"] = sim::static_motion(T, 1e9);
  auto source = SimulatedCameraSource::create(camera, tools(), options);
  ASSERT_TRUE(source);
  ASSERT_TRUE((*source)->open());
  auto first = (*source)->grab(std::chrono::milliseconds(1000));
  ASSERT_TRUE(first);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto asked = Clock::now();
  auto late = (*source)->grab(std::chrono::milliseconds(1000));
  const auto delivered = Clock::now();
  ASSERT_TRUE(late);
  const double gap_s = std::chrono::duration<double>(late->stamp - first->stamp).count();
  EXPECT_GT(gap_s, 0.45) << "the frames in between were dropped, not delivered late";
  // The frame delivered is the one due when it was asked for (or the next): its stamp lies within
  // one frame period before the call and no later than its return, however loaded the machine.
  const double before_call_s = std::chrono::duration<double>(asked - late->stamp).count();
  EXPECT_LE(before_call_s, 1.0 / 30.0 + 1e-3) << "a stale frame";
  EXPECT_LE(late->stamp, delivered) << "a frame from the future";
  EXPECT_TRUE((*source)->truth()[1].isApprox(T, 1e-12)) << "a scripted tool follows its motion";
}

TEST(CameraTracker, ImagesEndTheStreamCleanly) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "ignav_camera_tracker_images";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 3; ++i) cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)));
  auto marker_tracker = MarkerTracker::create(tools(), sim::PinholeCamera::webcam().intrinsics());
  ASSERT_TRUE(marker_tracker);
  CameraTracker tracker(image_source((dir / "*.png").string()), std::move(*marker_tracker));
  ASSERT_TRUE(tracker.connect());
  ASSERT_TRUE(tracker.start_tracking());
  for (int i = 0; i < 3; ++i) {
    const auto frame = tracker.next_frame(milliseconds(0));
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->tools[0].status, ToolStatus::missing);
  }
  const auto end = tracker.next_frame(milliseconds(0));
  ASSERT_FALSE(end);
  EXPECT_NE(end.error().message.find("end of stream"), std::string::npos);
  EXPECT_EQ(tracker.state(), TrackerState::fault);
  std::filesystem::remove_all(dir);
}

TEST(CameraTracker, AMissingCameraIsACleanError) {
  auto marker_tracker = MarkerTracker::create(tools(), sim::PinholeCamera::webcam().intrinsics());
  ASSERT_TRUE(marker_tracker);
  CameraTracker tracker(video_source("/no/such/video.mp4"), std::move(*marker_tracker));
  const auto r = tracker.connect();
  ASSERT_FALSE(r);
  EXPECT_EQ(tracker.state(), TrackerState::disconnected);
  CameraTracker none(image_source("/no/such/*.png"), *MarkerTracker::create(tools(), sim::PinholeCamera::webcam().intrinsics()));
  EXPECT_EQ(none.connect().error().code, Errc::not_found);
}

}  // namespace
}  // namespace ignav::tracking
