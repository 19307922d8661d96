// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/camera_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <thread>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/tracking/tracker_view.hpp"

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
  sim::SimulatedSceneOptions scene_options;
  scene_options.reference = "Reference";
  auto source = sim::SimulatedCameraSource::create(camera, tools(), scene_options);
  ASSERT_TRUE(source) << source.error().message;
  sim::SimulatedCameraSource* scene = source->get();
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

// The observer sees every image with what was found in it, and the tracker view draws that: the
// image scaled to 320 px, each marker outlined in its tool's colour (grey for a marker of no tool),
// each tracked tool's axes at its origin.
TEST(CameraTracker, ItsObserverAndTheTrackerViewShowWhatWasFound) {
  const auto camera = sim::PinholeCamera::webcam();
  auto source = sim::SimulatedCameraSource::create(camera, tools());
  ASSERT_TRUE(source);
  auto marker_tracker = MarkerTracker::create(tools(), camera.intrinsics());
  ASSERT_TRUE(marker_tracker);
  CameraTracker tracker(std::move(*source), std::move(*marker_tracker));
  int observed = 0;
  cv::Mat last_image;
  std::optional<MarkerFrame> last_frame;
  tracker.set_observer([&](const cv::Mat& image, const MarkerFrame& frame) {
    ++observed;
    last_image = image;
    last_frame = frame;
  });
  ASSERT_TRUE(tracker.connect());
  ASSERT_TRUE(tracker.start_tracking());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(tracker.next_frame(milliseconds(100)));
  EXPECT_EQ(observed, 3);
  ASSERT_TRUE(last_frame);
  ASSERT_GE(last_frame->markers.size(), 2u);
  EXPECT_EQ(last_image.cols, 640);

  // A marker of no tool (id 42) drawn where nothing else is: grey, where the tools' are coloured.
  MarkerFrame frame = *last_frame;
  frame.markers.push_back({42, {Eigen::Vector2d(20, 20), Eigen::Vector2d(80, 20), Eigen::Vector2d(80, 80), Eigen::Vector2d(20, 80)}});
  const cv::Mat view = draw_tracker_view(last_image, frame, tracker.marker_tracker().tools(), tracker.marker_tracker().camera());
  ASSERT_EQ(view.cols, 320);
  ASSERT_EQ(view.rows, 240);
  ASSERT_EQ(view.type(), CV_8UC3);
  const auto pixel = [&](const Eigen::Vector2d& p) { return view.at<cv::Vec3b>(static_cast<int>(std::lround(p.y() / 2)), static_cast<int>(std::lround(p.x() / 2))); };
  const auto coloured = [](const cv::Vec3b& c) { return std::max({c[0], c[1], c[2]}) - std::min({c[0], c[1], c[2]}) > 60; };
  for (const auto& m : last_frame->markers) {
    const Eigen::Vector2d mid = (m.corners_px[0] + m.corners_px[1]) / 2;  // the middle of its top side, on the outline
    EXPECT_TRUE(coloured(pixel(mid))) << "marker " << m.id << " outlined in its tool's colour";
  }
  const cv::Vec3b grey = pixel(Eigen::Vector2d(50, 20));
  EXPECT_FALSE(coloured(grey));
  EXPECT_NEAR(grey[0], 150, 40) << "a marker of no tool is outlined grey";
  // Each tracked tool's x axis (red) starts at its origin.
  for (std::size_t t = 0; t < frame.tools.size(); ++t) {
    if (frame.tools[t].status != ToolStatus::ok) continue;
    const Eigen::Vector3d origin = frame.tools[t].T_camera_tool.translation();
    const Eigen::Vector2d at = camera.project(origin);
    int red = 0;
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        const cv::Vec3b c = pixel(at + 2.0 * Eigen::Vector2d(dx, dy));
        red += c[2] > 180 && c[1] < 120 && c[0] < 120;
      }
    EXPECT_GT(red, 0) << "tool " << t << ": no axis drawn at its origin";
  }
  EXPECT_TRUE(draw_tracker_view(cv::Mat(), frame, tracker.marker_tracker().tools(), tracker.marker_tracker().camera()).empty());

  // The feed a page reads: a placeholder until the first image, then a view at most once a period.
  TrackerViewFeed feed(tracker.marker_tracker().tools(), tracker.marker_tracker().camera(), std::chrono::hours(1));
  const auto decoded = [&] {
    const auto jpeg = feed.jpeg();
    return cv::imdecode(std::vector<std::uint8_t>(jpeg->begin(), jpeg->end()), cv::IMREAD_COLOR);
  };
  const cv::Mat before = decoded();
  EXPECT_EQ(before.cols, 320);
  EXPECT_EQ(feed.views(), 0u);
  for (int i = 0; i < 3; ++i) feed.observe(last_image, *last_frame);
  EXPECT_EQ(feed.views(), 1u) << "one view per period";
  const cv::Mat after = decoded();
  ASSERT_EQ(after.cols, 320);
  ASSERT_EQ(after.rows, 240);
  EXPECT_GT(cv::norm(after, before, cv::NORM_L1), 0.0) << "the camera's view replaced the placeholder";
  const cv::Mat placeholder = tracker_view_placeholder("waiting for the camera");
  EXPECT_EQ(placeholder.cols, 320);
  EXPECT_EQ(placeholder.rows, 240);
}

// A slow reader does not slow the scene: a live camera drops the frames nobody took, and the
// scripted motions keep the wall clock's time.
TEST(CameraTracker, ASlowReaderMakesTheSimulatedWebcamDropFrames) {
  const sim::PinholeCamera camera = sim::PinholeCamera::webcam(320, 240);
  sim::SimulatedSceneOptions options;
  options.realtime = true;
  options.rate_hz = 30.0;
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0));
  T.translation() = Eigen::Vector3d(0, 0, 400);
  options.motions["Stylus"] = sim::static_motion(T, 1e9);
  auto source = sim::SimulatedCameraSource::create(camera, tools(), options);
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

TEST(DecodeImage, EveryFileKindBecomesAnEightBitImage) {
  cv::Mat grey(48, 64, CV_8UC1), colour(48, 64, CV_8UC3);
  cv::randu(grey, 0, 256);
  cv::randu(colour, 0, 256);
  // Each file decodes to `expected` exactly (a JPEG only to its type: it is lossy).
  const auto check = [](const cv::Mat& image, const std::string& ext, const cv::Mat& expected, bool exact, const std::string& what) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(ext, image, bytes)) << what;
    const auto decoded = decode_image(bytes);
    ASSERT_TRUE(decoded) << what << ": " << decoded.error().message;
    ASSERT_EQ(decoded->type(), expected.type()) << what;
    if (exact) {
      EXPECT_EQ(cv::norm(*decoded, expected, cv::NORM_INF), 0.0) << what;
    }
  };
  cv::Mat deep, rgba;
  grey.convertTo(deep, CV_16U, 256.0);
  cv::cvtColor(colour, rgba, cv::COLOR_BGR2BGRA);
  check(grey, ".png", grey, true, "8-bit grey PNG (the fast path)");
  check(colour, ".png", colour, true, "8-bit colour PNG, BGR as OpenCV orders it");
  check(deep, ".png", grey, true, "16-bit PNG, through OpenCV, scaled to 8 bits");
  check(rgba, ".png", colour, true, "RGBA PNG, alpha dropped");
  check(colour, ".jpg", colour, false, "JPEG");
  // Bytes that are no image, and a PNG cut short, are errors.
  const std::vector<std::uint8_t> junk{'n', 'o', 't', ' ', 'a', 'n', ' ', 'i', 'm', 'a', 'g', 'e'};
  EXPECT_EQ(decode_image(junk).error().code, Errc::io);
  EXPECT_EQ(decode_image(std::vector<std::uint8_t>{}).error().code, Errc::io) << "an empty file: an error, not OpenCV's exception";
  std::vector<std::uint8_t> png;
  cv::imencode(".png", grey, png);
  png.resize(png.size() / 2);
  EXPECT_FALSE(decode_image(png));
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
