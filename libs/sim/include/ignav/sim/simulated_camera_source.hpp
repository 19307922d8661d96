// SPDX-License-Identifier: BSD-3-Clause
// The simulated webcam as a camera source: the tracking library's CameraSource, fed by the
// simulated camera's renderer, with the ground truth of every frame.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "ignav/core/stamped.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::sim {

/// The simulated webcam looking at the tools: the reference (if any) still, 400 mm away; every other
/// tool moving freely beside it. Ground truth for each frame is kept.
struct SimulatedSceneOptions {
  std::optional<std::string> reference;
  double rate_hz = 30.0;
  RenderOptions render;
  std::uint32_t seed = 1;
  bool realtime = false;
  /// With N > 0, N frames are rendered when the source opens and then served in a loop, stamped
  /// with the wall clock when grabbed: a camera that costs nothing, for measuring the tracker's
  /// own rate and latency.
  int loop_frames = 0;
  /// Tools that follow a scripted motion instead (T_camera_tool at the scene's time), by name: a
  /// pointer going through a session, a reference clamped to a phantom.
  std::map<std::string, std::shared_ptr<const Motion>> motions;
};
class SimulatedCameraSource final : public tracking::CameraSource {
 public:
  [[nodiscard]] static Result<std::unique_ptr<SimulatedCameraSource>> create(const PinholeCamera& camera,
                                                                            std::vector<io::ToolDefinition> tools,
                                                                            const SimulatedSceneOptions& options = {});
  Result<void> open() override;
  Result<Stamped<cv::Mat>> grab(std::chrono::milliseconds timeout) override;
  [[nodiscard]] std::string describe() const override { return "simulated webcam"; }
  /// T_camera_tool of every tool in the last frame, in tool order.
  [[nodiscard]] const std::vector<Rigid3>& truth() const { return truth_; }

 private:
  SimulatedCameraSource(CameraRenderer renderer, std::vector<io::ToolDefinition> tools, const SimulatedSceneOptions& options);
  CameraRenderer renderer_;
  std::vector<io::ToolDefinition> tools_;
  SimulatedSceneOptions options_;
  /// Renders the next frame of the scene; `paced` waits until its time on the wall clock.
  [[nodiscard]] Result<Stamped<cv::Mat>> render_next(std::chrono::milliseconds timeout, bool paced);
  std::vector<Rigid3> truth_;
  std::vector<std::pair<cv::Mat, std::vector<Rigid3>>> loop_;  ///< pre-rendered frames and their truth
  std::size_t frame_ = 0;
  Clock::time_point start_{};
};

}  // namespace ignav::sim
