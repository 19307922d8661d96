// SPDX-License-Identifier: BSD-3-Clause
// The demo on a simulated webcam (`ignav navigate --demo --tracker camera:sim`): the webcam is
// first calibrated from rendered views of a printed checkerboard (the same detection and Zhang
// calibration as `ignav calibrate camera`), then it watches a printed-marker pointer going through
// the scripted session and a printed reference clamped beside the LEGO phantom, tracked with the
// calibrated intrinsics, not the simulation's.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "demo_session.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/sim/motions.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/tracker.hpp"
#include "plan.hpp"

namespace ignav::cli {

/// Checkerboard views rendered by the simulated webcam, detected and calibrated. The report holds
/// the RMS, the views used, and the error of fx and cx against the simulation's camera.
struct WebcamCalibration {
  io::CameraIntrinsics intrinsics;
  nlohmann::json report;
};
[[nodiscard]] Result<WebcamCalibration> calibrate_simulated_webcam(const sim::PinholeCamera& camera, int views = 12, std::uint32_t seed = 5);

struct WebcamDemo {
  std::unique_ptr<tracking::Tracker> tracker;  ///< poses relative to the reference
  tracking::CameraTracker* camera_tracker = nullptr;  ///< the same tracker, as the camera's (for the page's view)
  std::shared_ptr<sim::TouchableMotion> pointer_motion;
  std::shared_ptr<sim::HeldMotion> gate;  ///< the session's motion, started with the script
  DemoTimeline timeline;
  Rigid3 truth_T_image_reference = Rigid3::Identity();
  Eigen::Vector3d truth_tip = Eigen::Vector3d::Zero();
  Rigid3 T_camera_keyboard = Rigid3::Identity();
  nlohmann::json camera;  ///< the calibration's report
  std::string description;
};

/// tools: the printed pointer and reference (data/demo/webcam_tools.json); keyboard: a printed
/// virtual keyboard to put in the scene too.
[[nodiscard]] Result<WebcamDemo> make_webcam_demo(const Volume& ct, const Plan& plan, const std::filesystem::path& tools,
                                                  const std::optional<io::ToolDefinition>& keyboard, const std::string& pointer,
                                                  const std::string& reference);

}  // namespace ignav::cli
