// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_camera_source.hpp"

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"
#include "ignav/tracking/pacing.hpp"

namespace ignav::sim {

Result<std::unique_ptr<SimulatedCameraSource>> SimulatedCameraSource::create(const PinholeCamera& camera,
                                                                            std::vector<io::ToolDefinition> tools,
                                                                            const SimulatedSceneOptions& options) {
  if (tools.empty()) return fail(Errc::invalid_argument, "the simulated scene needs at least one tool");
  if (!(options.rate_hz > 0)) return fail(Errc::invalid_argument, fmt::format("rate {} Hz must be > 0", options.rate_hz));
  auto renderer = CameraRenderer::create(camera, options.render);
  if (!renderer) return std::unexpected(renderer.error());
  return std::unique_ptr<SimulatedCameraSource>(new SimulatedCameraSource(std::move(*renderer), std::move(tools), options));
}

SimulatedCameraSource::SimulatedCameraSource(CameraRenderer renderer, std::vector<io::ToolDefinition> tools,
                                             const SimulatedSceneOptions& options)
    : renderer_(std::move(renderer)), tools_(std::move(tools)), options_(options) {}

Result<void> SimulatedCameraSource::open() {
  frame_ = 0;
  start_ = Clock::now();
  loop_.clear();
  if (options_.loop_frames > 0) {
    for (int i = 0; i < options_.loop_frames; ++i) {
      auto shot = render_next(std::chrono::milliseconds(0), /*paced=*/false);
      if (!shot) return std::unexpected(shot.error());
      loop_.emplace_back(shot->value, truth_);
    }
    frame_ = 0;
  }
  return {};
}

Result<Stamped<cv::Mat>> SimulatedCameraSource::grab(std::chrono::milliseconds timeout) {
  if (loop_.empty()) return render_next(timeout, options_.realtime);
  const auto& [image, truth] = loop_[frame_++ % loop_.size()];
  truth_ = truth;
  return Stamped<cv::Mat>{image, Clock::now()};
}

Result<Stamped<cv::Mat>> SimulatedCameraSource::render_next(std::chrono::milliseconds timeout, bool paced) {
  if (paced) {
    // A camera does not wait for a slow reader: frames it could not deliver in time are dropped,
    // and the scene keeps the wall clock's time.
    const auto behind = std::chrono::duration<double>(Clock::now() - start_).count() * options_.rate_hz;
    if (behind > static_cast<double>(frame_) + 1.0) frame_ = static_cast<std::size_t>(behind);
  }
  const double t = static_cast<double>(frame_) / options_.rate_hz;
  const auto due = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
  if (paced) {
    if (auto ok = tracking::wait_until(due, timeout); !ok) return std::unexpected(ok.error());
  }
  ++frame_;
  // The reference lies still, tilted towards the camera; the other tools sway beside it.
  std::vector<sim::PrintedSheet> sheets;
  truth_.clear();
  std::size_t moving = 0;
  for (const io::ToolDefinition& tool : tools_) {
    Rigid3 T = Rigid3::Identity();
    if (const auto scripted = options_.motions.find(tool.name); scripted != options_.motions.end()) {
      T = scripted->second->T_tracker_tool(t);
    } else if (options_.reference && tool.name == *options_.reference) {
      T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + 0.6, 0, 0));
      T.translation() = Eigen::Vector3d(-60, 40, 450);
    } else {
      const double phase = 1.3 * static_cast<double>(moving++) + 0.1 * options_.seed;
      T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + 0.5 + 0.25 * std::sin(0.7 * t + phase),
                                           0.3 * std::sin(0.5 * t + 2 * phase), 0.4 * std::sin(0.3 * t + phase)));
      T.translation() = Eigen::Vector3d(50 + 40 * std::sin(0.4 * t + phase), -20 + 30 * std::cos(0.6 * t + phase),
                                        420 + 60 * std::sin(0.25 * t + phase));
    }
    truth_.push_back(T);
    for (const io::MarkerDefinition& m : tool.markers) {
      auto sheet = sim::aruco_marker_sheet(tool.dictionary, m.id, m.size_mm, T * m.T_tool_marker);
      if (!sheet) return std::unexpected(sheet.error());
      sheets.push_back(std::move(*sheet));
    }
  }
  const sim::RenderedImage shot = renderer_.render(sheets, Rigid3::Identity());
  return Stamped<cv::Mat>{shot.image, due};
}

}  // namespace ignav::sim
