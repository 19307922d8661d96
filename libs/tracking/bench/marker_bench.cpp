// SPDX-License-Identifier: BSD-3-Clause
// Per-frame cost of ignav's marker tracking (detection, corner refinement, pose, tool solve) against
// OpenCV's bare cv::aruco::detectMarkers with default parameters, on the same rendered frames: two
// four-marker tools in view, one thread.
#include <numbers>

#include <benchmark/benchmark.h>
#include <opencv2/aruco.hpp>
#include <opencv2/core/utility.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/tracking/marker_tracker.hpp"

namespace {

using namespace ignav;

io::ToolDefinition cube(std::string name, int first_id) {
  io::ToolDefinition tool{std::move(name), "DICT_4X4_50", {}, std::nullopt};
  for (int face = 0; face < 4; ++face) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, face * std::numbers::pi / 2)) * so3_exp(Eigen::Vector3d(0, std::numbers::pi / 2, 0));
    T.translation() = T.linear() * Eigen::Vector3d(0, 0, 25.0);
    tool.markers.push_back(io::MarkerDefinition{first_id + face, 35.0, T});
  }
  return tool;
}

struct Scene {
  sim::PinholeCamera camera;
  std::vector<io::ToolDefinition> tools;
  cv::Mat image;
};

Scene scene(int width, int height) {
  Scene s{sim::PinholeCamera::webcam(width, height), {cube("A", 0), cube("B", 10)}, {}};
  auto renderer = sim::CameraRenderer::create(s.camera);
  std::vector<sim::PrintedSheet> sheets;
  for (int t = 0; t < 2; ++t) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(-std::numbers::pi / 2 + 0.4, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0, 0.5 + t));
    T.translation() = Eigen::Vector3d(t == 0 ? -70 : 70, 0, 380);
    for (const auto& m : s.tools[static_cast<std::size_t>(t)].markers) {
      sheets.push_back(*sim::aruco_marker_sheet("DICT_4X4_50", m.id, m.size_mm, T * m.T_tool_marker));
    }
  }
  s.image = renderer->render(sheets, Rigid3::Identity()).image;
  return s;
}

void BM_TrackFrame_Ours(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto tracker = tracking::MarkerTracker::create(s.tools, s.camera.intrinsics());
  Result<tracking::MarkerFrame> frame = fail(Errc::invalid_argument, "not run");
  for (auto _ : state) {
    frame = tracker->track(s.image, Clock::time_point{});
    benchmark::DoNotOptimize(frame);
  }
  if (!frame || frame->tools[0].status != ToolStatus::ok || frame->tools[1].status != ToolStatus::ok) {
    state.SkipWithError("wrong answer: both tools must be tracked");
  }
  state.counters["markers"] = frame ? static_cast<double>(frame->markers.size()) : 0;
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_TrackFrame_OpenCvDetectMarkers(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  for (auto _ : state) {
    cv::aruco::detectMarkers(s.image, dictionary, corners, ids, params);
    benchmark::DoNotOptimize(ids.data());
  }
  if (ids.size() < 4) state.SkipWithError("wrong answer: the visible markers must be found");
  state.counters["markers"] = static_cast<double>(ids.size());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_TrackFrame_Ours)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackFrame_OpenCvDetectMarkers)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);

}  // namespace
