// SPDX-License-Identifier: BSD-3-Clause
// Marker tracking against the simulated webcam, whose every rendered pose is known.
#include "ignav/tracking/marker_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::tracking {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr unsigned kSeed = 7;

/// Pose of a tool facing the camera (its z towards the camera) at distance z_mm, tilted about its
/// x axis then turned about the viewing axis.
Rigid3 in_view(double z_mm, double tilt_rad, double turn_rad = 0.0, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0, 0, turn_rad)) * so3_exp(Eigen::Vector3d(kPi, 0, 0)) * so3_exp(Eigen::Vector3d(tilt_rad, 0, 0));
  T.translation() = Eigen::Vector3d(0, 0, z_mm) + offset;
  return T;
}

io::ToolDefinition single_marker_tool(std::string name, int id, double size_mm) {
  return io::ToolDefinition{std::move(name), "DICT_4X4_50", {io::MarkerDefinition{id, size_mm, Rigid3::Identity()}}, std::nullopt};
}

/// A 40 mm cube with a 30 mm marker on each side face: seen from any side.
io::ToolDefinition cube_tool() {
  io::ToolDefinition tool{"Cube", "DICT_4X4_50", {}, std::nullopt};
  for (int face = 0; face < 4; ++face) {
    Rigid3 T = Rigid3::Identity();
    // Face normals +x, +y, -x, -y: rotate the marker (normal +z) down onto the side, then about z.
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, face * kPi / 2)) * so3_exp(Eigen::Vector3d(0, kPi / 2, 0));
    T.translation() = T.linear() * Eigen::Vector3d(0, 0, 20.0);
    tool.markers.push_back(io::MarkerDefinition{20 + face, 30.0, T});
  }
  return tool;
}

std::vector<sim::PrintedSheet> sheets_of(const io::ToolDefinition& tool, const Rigid3& T_world_tool) {
  std::vector<sim::PrintedSheet> sheets;
  for (const auto& m : tool.markers) {
    auto sheet = sim::aruco_marker_sheet(tool.dictionary, m.id, m.size_mm, T_world_tool * m.T_tool_marker);
    EXPECT_TRUE(sheet) << sheet.error().message;
    sheets.push_back(*sheet);
  }
  return sheets;
}

struct Scene {
  sim::CameraRenderer renderer;
  MarkerTracker tracker;
};

Scene scene(std::vector<io::ToolDefinition> tools, MarkerTrackerOptions options = {}) {
  const auto camera = sim::PinholeCamera::webcam();
  auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.noise_sigma = 2.0, .seed = kSeed});
  auto tracker = MarkerTracker::create(std::move(tools), camera.intrinsics(), options);
  EXPECT_TRUE(renderer && tracker);
  return Scene{std::move(*renderer), std::move(*tracker)};
}

struct PoseCase {
  double z_mm;
  double tilt_deg;
};

class SingleMarkerPose : public ::testing::TestWithParam<PoseCase> {};

TEST_P(SingleMarkerPose, MatchesTheTruthOverDistanceAndTilt) {
  const auto [z_mm, tilt_deg] = GetParam();
  Scene s = scene({single_marker_tool("Marker", 7, 50.0)});
  const Rigid3 T_true = in_view(z_mm, tilt_deg * kPi / 180, 0.4, Eigen::Vector3d(30, -20, 0));
  const auto shot = s.renderer.render(sheets_of(s.tracker.tools()[0], T_true), Rigid3::Identity());
  const auto frame = s.tracker.track(shot.image, Clock::time_point{});
  ASSERT_TRUE(frame) << frame.error().message;
  const ToolEstimate& e = frame->tools[0];
  ASSERT_EQ(e.status, ToolStatus::ok) << z_mm << " mm, " << tilt_deg << " deg, rms " << e.rms_px << " vs " << e.second_rms_px;
  // Tolerances from this sweep with 2 grey levels of noise: depth is the weak axis of a lone
  // marker (about 0.5 % of the distance), rotation within 2 degrees.
  EXPECT_LT(translation_distance_mm(e.T_camera_tool, T_true), 0.01 * z_mm) << z_mm << " mm, " << tilt_deg << " deg";
  EXPECT_LT(rotation_angle_rad(e.T_camera_tool, T_true), 2.0 * kPi / 180) << z_mm << " mm, " << tilt_deg << " deg";
  EXPECT_LT(e.rms_px, 0.5);
  EXPECT_EQ(e.markers, 1);
}

INSTANTIATE_TEST_SUITE_P(DistanceAndTilt, SingleMarkerPose,
                         ::testing::Values(PoseCase{250, 35}, PoseCase{400, 45}, PoseCase{600, 55}, PoseCase{400, 25}));

TEST(Ambiguity, ASmallFarMarkerIsReportedAmbiguousNeverWrong) {
  // Small and far, a lone marker's two IPPE poses (mirrored about the line of sight) explain its
  // noisy corners equally well: the tracker must say so rather than guess.
  Scene s = scene({single_marker_tool("Marker", 7, 30.0)});
  int ambiguous = 0;
  for (double tilt_deg : {6.0, 10.0, 14.0, 18.0, 22.0}) {
    for (double z : {800.0, 1100.0}) {
      const Rigid3 T_true = in_view(z, tilt_deg * kPi / 180, 0.3);
      auto fresh = MarkerTracker::create(s.tracker.tools(), sim::PinholeCamera::webcam().intrinsics());  // no history
      ASSERT_TRUE(fresh);
      const auto frame = fresh->track(s.renderer.render(sheets_of(s.tracker.tools()[0], T_true), Rigid3::Identity()).image,
                                      Clock::time_point{});
      ASSERT_TRUE(frame);
      const ToolEstimate& e = frame->tools[0];
      ASSERT_NE(e.status, ToolStatus::missing);
      if (e.status == ToolStatus::ambiguous) {
        ++ambiguous;
        EXPECT_EQ(frame->tracking.tools[0].status, ToolStatus::ambiguous);  // never passed on as a pose
      } else {
        EXPECT_LT(rotation_angle_rad(e.T_camera_tool, T_true), 5.0 * kPi / 180)
            << "an ok pose must be right: " << z << " mm, " << tilt_deg << " deg";
      }
    }
  }
  // A sweep of these ten views flags nine as ambiguous (and the tenth is right).
  EXPECT_GE(ambiguous, 3);
}

TEST(Ambiguity, ThePreviousFrameResolvesIt) {
  Scene s = scene({single_marker_tool("Marker", 7, 40.0)});
  // An oblique view first (unambiguous), then the marker turns nearly face on.
  const Rigid3 oblique = in_view(500, 40 * kPi / 180, 0.3);
  auto first = s.tracker.track(s.renderer.render(sheets_of(s.tracker.tools()[0], oblique), Rigid3::Identity()).image, Clock::time_point{});
  ASSERT_TRUE(first);
  ASSERT_EQ(first->tools[0].status, ToolStatus::ok);
  for (double tilt_deg : {30.0, 20.0, 12.0, 6.0, 2.0}) {
    const Rigid3 T_true = in_view(500, tilt_deg * kPi / 180, 0.3);
    auto frame = s.tracker.track(s.renderer.render(sheets_of(s.tracker.tools()[0], T_true), Rigid3::Identity()).image, Clock::time_point{});
    ASSERT_TRUE(frame);
    ASSERT_EQ(frame->tools[0].status, ToolStatus::ok) << tilt_deg << " deg";
    EXPECT_LT(rotation_angle_rad(frame->tools[0].T_camera_tool, T_true), 5.0 * kPi / 180) << tilt_deg << " deg";
  }
}

TEST(Ambiguity, HistoryIsForgottenWhenTheToolIsNotSeen) {
  // A 40 mm marker 600 mm away: alone it is unambiguous from 20 degrees of tilt up, ambiguous at 14.
  Scene s = scene({single_marker_tool("Marker", 7, 40.0)});
  const auto track_at = [&](double tilt_deg) {
    const Rigid3 T = in_view(600, tilt_deg * kPi / 180, 0.3);
    auto frame = s.tracker.track(s.renderer.render(sheets_of(s.tracker.tools()[0], T), Rigid3::Identity()).image, Clock::time_point{});
    EXPECT_TRUE(frame);
    return frame->tools[0].status;
  };
  // Followed from an oblique view, the history carries the pose to a view that alone is ambiguous.
  for (double tilt : {40.0, 30.0, 20.0}) ASSERT_EQ(track_at(tilt), ToolStatus::ok) << tilt << " deg";
  ASSERT_EQ(track_at(14.0), ToolStatus::ok) << "history resolves 14 deg";
  // Out of sight for a frame (covered by a hand), then back in the same ambiguous view.
  auto gone = s.tracker.track(cv::Mat(480, 640, CV_8UC1, cv::Scalar(120)), Clock::time_point{});
  ASSERT_TRUE(gone);
  EXPECT_EQ(gone->tools[0].status, ToolStatus::missing);
  EXPECT_EQ(track_at(14.0), ToolStatus::ambiguous) << "a pose from before the gap must not decide";
}

TEST(MultiMarkerTool, IsTrackedFromEverySide) {
  Scene s = scene({cube_tool()});
  for (int side = 0; side < 8; ++side) {
    // The cube stands upright (its z along the camera's -y), turned about its own axis.
    Rigid3 T_true = Rigid3::Identity();
    T_true.linear() = so3_exp(Eigen::Vector3d(-kPi / 2 + 0.35, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0, side * kPi / 4 + 0.2));
    T_true.translation() = Eigen::Vector3d(10, 5, 350);
    const auto shot = s.renderer.render(sheets_of(s.tracker.tools()[0], T_true), Rigid3::Identity());
    const auto frame = s.tracker.track(shot.image, Clock::time_point{});
    ASSERT_TRUE(frame);
    const ToolEstimate& e = frame->tools[0];
    ASSERT_EQ(e.status, ToolStatus::ok) << "side " << side << ", markers " << e.markers;
    EXPECT_GE(e.markers, 1);
    EXPECT_LT(translation_distance_mm(e.T_camera_tool, T_true), 3.0) << "side " << side;
    EXPECT_LT(rotation_angle_rad(e.T_camera_tool, T_true), 2.0 * kPi / 180) << "side " << side;
  }
}

TEST(ReferenceFrame, RelativePoseIsUnchangedWhenTheCameraMoves) {
  MarkerTrackerOptions options;
  options.reference = "Reference";
  Scene s = scene({single_marker_tool("Reference", 1, 60.0), cube_tool()}, options);
  const Rigid3 T_world_reference = in_view(500, 35 * kPi / 180, 0.0, Eigen::Vector3d(-70, 0, 0));
  Rigid3 T_world_cube = Rigid3::Identity();
  T_world_cube.linear() = so3_exp(Eigen::Vector3d(-kPi / 2 + 0.4, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0, 0.6));
  T_world_cube.translation() = Eigen::Vector3d(60, 10, 480);
  const Rigid3 T_reference_cube_true = T_world_reference.inverse() * T_world_cube;
  std::vector<sim::PrintedSheet> sheets = sheets_of(s.tracker.tools()[0], T_world_reference);
  for (auto& sheet : sheets_of(s.tracker.tools()[1], T_world_cube)) sheets.push_back(sheet);
  std::vector<Rigid3> relative;
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.1, -0.15, 0.05), Eigen::Vector3d(-0.12, 0.1, -0.2)}) {
    Rigid3 T_camera_world = Rigid3::Identity();
    T_camera_world.linear() = so3_exp(w);
    T_camera_world.translation() = Eigen::Vector3d(20 * w.y(), -30 * w.x(), 40 * w.z());
    const auto frame = s.tracker.track(s.renderer.render(sheets, T_camera_world).image, Clock::time_point{});
    ASSERT_TRUE(frame);
    ASSERT_EQ(frame->tracking.tracker.name, "Reference");
    ASSERT_EQ(frame->tracking.tools.size(), 1u);
    ASSERT_EQ(frame->tracking.tools[0].status, ToolStatus::ok);
    relative.push_back(frame->tracking.tools[0].T_tracker_tool);
  }
  for (const Rigid3& T : relative) {
    EXPECT_LT(translation_distance_mm(T, T_reference_cube_true), 4.0);
    EXPECT_LT(rotation_angle_rad(T, T_reference_cube_true), 2.5 * kPi / 180);
  }
}

TEST(ReferenceFrame, ToolsAreMissingWhileTheReferenceIsNotSeen) {
  MarkerTrackerOptions options;
  options.reference = "Reference";
  Scene s = scene({single_marker_tool("Reference", 1, 60.0), cube_tool()}, options);
  Rigid3 T_world_cube = Rigid3::Identity();
  T_world_cube.linear() = so3_exp(Eigen::Vector3d(-kPi / 2 + 0.4, 0, 0.3));
  T_world_cube.translation() = Eigen::Vector3d(0, 0, 400);
  const auto frame = s.tracker.track(s.renderer.render(sheets_of(s.tracker.tools()[1], T_world_cube), Rigid3::Identity()).image,
                                     Clock::time_point{});
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->tools[1].status, ToolStatus::ok);            // seen by the camera
  EXPECT_EQ(frame->tracking.tools[0].status, ToolStatus::missing);  // but no pose relative to the reference
}

/// Two cubes moving across the view, frame by frame.
std::vector<sim::PrintedSheet> two_cubes(const io::ToolDefinition& a, const io::ToolDefinition& b, int frame,
                                         const Eigen::Vector3d& jump_a_mm = Eigen::Vector3d::Zero()) {
  std::vector<sim::PrintedSheet> sheets;
  for (int t = 0; t < 2; ++t) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(-kPi / 2 + 0.4, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0, 0.5 + t + 0.05 * frame));
    T.translation() = Eigen::Vector3d((t == 0 ? -80 : 60) + 4.0 * frame, 2.0 * frame, 380) + (t == 0 ? jump_a_mm : Eigen::Vector3d::Zero());
    for (auto& sheet : sheets_of(t == 0 ? a : b, T)) sheets.push_back(sheet);
  }
  return sheets;
}

TEST(SearchNearLast, FindsWhatTheFullImageSearchFinds) {
  auto b = cube_tool();
  b.name = "CubeB";
  for (auto& m : b.markers) m.id += 10;
  const std::vector<io::ToolDefinition> tools{cube_tool(), b};
  Scene near = scene(tools);
  MarkerTrackerOptions whole;
  whole.search_near_last = false;
  auto full = MarkerTracker::create(tools, sim::PinholeCamera::webcam().intrinsics(), whole);
  ASSERT_TRUE(full);
  int windowed = 0;
  for (int f = 0; f < 20; ++f) {
    const cv::Mat image = near.renderer.render(two_cubes(tools[0], tools[1], f), Rigid3::Identity()).image;
    const auto a = near.tracker.track(image, Clock::time_point{});
    const auto c = full->track(image, Clock::time_point{});
    ASSERT_TRUE(a && c);
    windowed += a->full_search ? 0 : 1;
    ASSERT_EQ(a->markers.size(), c->markers.size()) << "frame " << f;
    for (const auto& m : c->markers) {
      const auto it = std::find_if(a->markers.begin(), a->markers.end(), [&](const MarkerObservation& o) { return o.id == m.id; });
      ASSERT_NE(it, a->markers.end()) << "marker " << m.id << " in frame " << f;
      for (std::size_t k = 0; k < 4; ++k) EXPECT_LT((it->corners_px[k] - m.corners_px[k]).norm(), 0.05) << "frame " << f;
    }
    for (std::size_t t = 0; t < 2; ++t) {
      ASSERT_EQ(a->tools[t].status, ToolStatus::ok);
      EXPECT_LT(translation_distance_mm(a->tools[t].T_camera_tool, c->tools[t].T_camera_tool), 0.05);
    }
  }
  // A full search every 10th frame, and when a face turns out of sight (fewer markers than last
  // time); most frames search only near the tools.
  EXPECT_GE(windowed, 14);
}

TEST(SearchNearLast, FallsBackToTheFullImageWhenAToolJumps) {
  auto b = cube_tool();
  b.name = "CubeB";
  for (auto& m : b.markers) m.id += 10;
  Scene s = scene({cube_tool(), b});
  const cv::Mat still = s.renderer.render(two_cubes(s.tracker.tools()[0], b, 0), Rigid3::Identity()).image;
  ASSERT_TRUE(s.tracker.track(still, Clock::time_point{}));
  ASSERT_FALSE(s.tracker.track(still, Clock::time_point{})->full_search);
  // Cube A leaps 120 mm (far outside its window): found in the same frame by the full search.
  const auto leap = s.tracker.track(s.renderer.render(two_cubes(s.tracker.tools()[0], b, 0, Eigen::Vector3d(-70, -100, 0)), Rigid3::Identity()).image,
                                    Clock::time_point{});
  ASSERT_TRUE(leap);
  EXPECT_TRUE(leap->full_search);
  EXPECT_EQ(leap->tools[0].status, ToolStatus::ok);
  EXPECT_EQ(leap->tools[1].status, ToolStatus::ok);
}

TEST(SearchNearLast, AToolComingIntoViewIsFoundWithinTheFullSearchInterval) {
  auto b = cube_tool();
  b.name = "CubeB";
  for (auto& m : b.markers) m.id += 10;
  MarkerTrackerOptions options;
  options.full_search_every = 5;
  Scene s = scene({cube_tool(), b}, options);
  const auto a_only = [&](int f) {
    auto sheets = two_cubes(s.tracker.tools()[0], b, f);
    sheets.resize(4);  // cube A's four sheets only
    return sheets;
  };
  for (int f = 0; f < 3; ++f) ASSERT_TRUE(s.tracker.track(s.renderer.render(a_only(f), Rigid3::Identity()).image, Clock::time_point{}));
  int frames_to_find = 0;
  for (int f = 3; f < 12; ++f) {
    const auto frame = s.tracker.track(s.renderer.render(two_cubes(s.tracker.tools()[0], b, f), Rigid3::Identity()).image,
                                       Clock::time_point{});
    ASSERT_TRUE(frame);
    ++frames_to_find;
    if (frame->tools[1].status == ToolStatus::ok) break;
  }
  EXPECT_LE(frames_to_find, 5);
}

TEST(SearchNearLast, SearchesOnlyTheWindowsWhileEveryMarkerIsInView) {
  // Two single-marker tools, both always in view: after the first frame nothing is left to find,
  // so no periodic full search. A cube never shows all four faces: it keeps the periodic search.
  std::vector<io::ToolDefinition> pair{single_marker_tool("A", 1, 40.0), single_marker_tool("B", 2, 40.0)};
  Scene s = scene(pair);
  Scene cube = scene({cube_tool()});
  int full_pair = 0, full_cube = 0;
  for (int f = 0; f < 25; ++f) {
    std::vector<sim::PrintedSheet> sheets;
    for (int t = 0; t < 2; ++t) {
      Rigid3 T = Rigid3::Identity();
      T.linear() = so3_exp(Eigen::Vector3d(kPi + 0.2, 0.1 * t, 0.02 * f));
      T.translation() = Eigen::Vector3d((t == 0 ? -60 : 60) + 1.5 * f, 10, 420);
      sheets.push_back(*sim::aruco_marker_sheet("DICT_4X4_50", t + 1, 40.0, T));
    }
    const auto frame = s.tracker.track(s.renderer.render(sheets, Rigid3::Identity()).image, Clock::time_point{});
    ASSERT_TRUE(frame);
    ASSERT_EQ(frame->tools[0].status, ToolStatus::ok) << "frame " << f;
    ASSERT_EQ(frame->tools[1].status, ToolStatus::ok) << "frame " << f;
    full_pair += frame->full_search ? 1 : 0;
    Rigid3 T_cube = Rigid3::Identity();
    T_cube.linear() = so3_exp(Eigen::Vector3d(-kPi / 2 + 0.4, 0, 0.6 + 0.01 * f));
    T_cube.translation() = Eigen::Vector3d(f, 0, 380);
    const auto c = cube.tracker.track(cube.renderer.render(sheets_of(cube.tracker.tools()[0], T_cube), Rigid3::Identity()).image,
                                      Clock::time_point{});
    ASSERT_TRUE(c);
    full_cube += c->full_search ? 1 : 0;
  }
  EXPECT_EQ(full_pair, 1) << "only the first frame";
  EXPECT_GE(full_cube, 3) << "frames 0, 10 and 20 at least";
}

TEST(MarkerTracker, BadConfigurationsAndImages) {
  const auto camera = sim::PinholeCamera::webcam().intrinsics();
  auto other = single_marker_tool("B", 1, 30);
  other.dictionary = "DICT_5X5_50";
  EXPECT_FALSE(MarkerTracker::create({single_marker_tool("A", 1, 30), other}, camera));
  EXPECT_NE(MarkerTracker::create({single_marker_tool("A", 1, 30), single_marker_tool("B", 1, 30)}, camera).error().message.find("used by two tools"),
            std::string::npos);
  MarkerTrackerOptions options;
  options.reference = "Nobody";
  EXPECT_FALSE(MarkerTracker::create({single_marker_tool("A", 1, 30)}, camera, options));
  EXPECT_FALSE(MarkerTracker::create({}, camera));
  auto tracker = MarkerTracker::create({single_marker_tool("A", 1, 30)}, camera);
  ASSERT_TRUE(tracker);
  EXPECT_FALSE(tracker->track(cv::Mat(), Clock::time_point{}));
  EXPECT_FALSE(tracker->track(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), Clock::time_point{}));  // wrong size
  const auto empty = tracker->track(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), Clock::time_point{});
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->tools[0].status, ToolStatus::missing);
}

}  // namespace
}  // namespace ignav::tracking
