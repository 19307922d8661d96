// SPDX-License-Identifier: BSD-3-Clause
#include "webcam_demo.hpp"

#include <chrono>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/sim/motions.hpp"
#include "ignav/sim/scene.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/detection.hpp"

namespace ignav::cli {

using nlohmann::json;

Result<WebcamCalibration> calibrate_simulated_webcam(const sim::PinholeCamera& camera, int views, std::uint32_t seed) {
  const auto start = std::chrono::steady_clock::now();
  constexpr int kCols = 9, kRows = 6;
  constexpr double kSquare = 25.0;
  auto board = sim::checkerboard_sheet(kCols, kRows, kSquare, Rigid3::Identity());
  if (!board) return std::unexpected(board.error());
  auto renderer = sim::CameraRenderer::create(camera, sim::RenderOptions{.seed = seed});
  if (!renderer) return std::unexpected(renderer.error());
  std::vector<Eigen::Vector3d> p_board;
  for (int r = 0; r < kRows; ++r)
    for (int k = 0; k < kCols; ++k) p_board.emplace_back(k * kSquare, r * kSquare, 0.0);
  // The board held at varied distances and tilts over the whole image, as a calibration protocol asks.
  std::mt19937 rng(seed);
  const sim::BoardPoseSpread spread{.tilt = 0.9, .fill = 0.6, .depth = 0.5, .across = 0.8};
  std::vector<calibration::CalibrationView> found;
  int rendered = 0;
  for (; static_cast<int>(found.size()) < views && rendered < 4 * views; ++rendered) {
    auto view = sim::render_board_view(*renderer, camera, *board, spread, rng);
    if (!view) return std::unexpected(view.error());
    auto corners = tracking::detect_checkerboard(view->shot.image, kCols, kRows);
    if (!corners) continue;  // as a real one would be: that view is left out
    found.push_back({fmt::format("view_{:02d}", found.size()), p_board, std::move(*corners)});
  }
  auto result = calibration::calibrate_camera(found, camera.width, camera.height);
  if (!result) return fail(result.error(), fmt::format("calibrating the simulated webcam on {} of {} views: ", found.size(), rendered));
  WebcamCalibration out;
  out.intrinsics.image_width = camera.width;
  out.intrinsics.image_height = camera.height;
  out.intrinsics.K = result->K;
  out.intrinsics.distortion = result->distortion;
  out.intrinsics.rms_px = result->rms_px;
  out.report = {{"views", found.size()},
                {"views_rendered", rendered},
                {"board", fmt::format("checkerboard {}x{} inner corners, {:g} mm squares", kCols, kRows, kSquare)},
                {"rms_px", result->rms_px},
                {"fx_px", result->K(0, 0)},
                {"fx_error_percent", 100.0 * (result->K(0, 0) - camera.fx) / camera.fx},
                {"cx_error_px", result->K(0, 2) - camera.cx},
                {"cy_error_px", result->K(1, 2) - camera.cy},
                {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  return out;
}

namespace {

/// A card facing the camera (its z towards the lens) at p_camera, tilted a little.
Rigid3 facing_camera(const Eigen::Vector3d& p_camera, const Eigen::Vector3d& tilt) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0)) * so3_exp(tilt);
  T.translation() = p_camera;
  return T;
}

}  // namespace

Result<WebcamDemo> make_webcam_demo(const Volume& ct, const Plan& plan, const std::filesystem::path& tools_path,
                                    const std::optional<io::ToolDefinition>& keyboard, const std::string& pointer, const std::string& reference) {
  auto tools = io::read_tool_definitions(tools_path);
  if (!tools) return std::unexpected(tools.error());
  const auto has = [&](const std::string& name) { return std::any_of(tools->begin(), tools->end(), [&](const io::ToolDefinition& t) { return t.name == name; }); };
  if (!has(pointer) || !has(reference))
    return fail(Errc::not_found, fmt::format("{}: the webcam demo needs the tools '{}' and '{}'", tools_path.string(), pointer, reference));
  if (keyboard) tools->push_back(*keyboard);

  // 1. Calibrate the webcam (the truth stays with the simulation).
  const sim::PinholeCamera camera = sim::PinholeCamera::webcam(640, 480, 60.0);
  auto calibrated = calibrate_simulated_webcam(camera);
  if (!calibrated) return std::unexpected(calibrated.error());

  // 2. The scene: the CT's centre 520 mm in front of the webcam, its superior side facing it; the
  // reference and the keyboard beside the phantom; the pointer going through the session.
  const Eigen::Vector3d centre = ct.centre_lps_mm();
  const Rigid3 T_camera_image = sim::volume_facing_device(ct, 520.0);
  const Rigid3 T_camera_reference = facing_camera(T_camera_image * (centre + Eigen::Vector3d(-110, 70, 20)), Eigen::Vector3d(-0.25, -0.2, 0));
  const Rigid3 T_camera_keyboard = facing_camera(T_camera_image * (centre + Eigen::Vector3d(95, 75, 30)), Eigen::Vector3d(-0.2, 0.1, 0));
  const Eigen::Vector3d tip(0, 0, -150);  // the card's centre 150 mm up the shaft (the truth; the demo calibrates it)
  auto session = demo_motion(plan, T_camera_image, tip);
  if (!session) return std::unexpected(session.error());
  auto touchable = std::make_shared<sim::TouchableMotion>(session->motion, tip);

  sim::SimulatedSceneOptions scene;
  scene.reference = reference;
  scene.realtime = true;
  scene.rate_hz = 30.0;
  scene.render.supersampling = 2;
  scene.motions[pointer] = touchable;
  scene.motions[reference] = sim::static_motion(T_camera_reference, 1e9);
  if (keyboard) scene.motions[keyboard->name] = sim::static_motion(T_camera_keyboard, 1e9);
  auto source = sim::SimulatedCameraSource::create(camera, *tools, scene);
  if (!source) return std::unexpected(source.error());
  tracking::MarkerTrackerOptions options;
  options.reference = reference;
  options.filter = tracking::OneEuroOptions{};  // a webcam's poses jitter: smoothed, as ignav track --filter does
  auto marker_tracker = tracking::MarkerTracker::create(*tools, calibrated->intrinsics, options);
  if (!marker_tracker) return std::unexpected(marker_tracker.error());

  WebcamDemo demo;
  auto camera_tracker = std::make_unique<tracking::CameraTracker>(std::move(*source), std::move(*marker_tracker));
  demo.camera_tracker = camera_tracker.get();
  demo.tracker = std::move(camera_tracker);
  demo.pointer_motion = touchable;
  demo.timeline = session->timeline;
  demo.gate = session->gate;
  demo.truth_T_image_reference = T_camera_image.inverse() * T_camera_reference;
  demo.truth_tip = tip;
  demo.T_camera_keyboard = T_camera_keyboard;
  demo.camera = calibrated->report;
  demo.description = fmt::format("simulated webcam ({}x{}, 30 Hz), calibrated on {} checkerboard views (RMS {:.2f} px), printed markers",
                                 camera.width, camera.height, calibrated->report["views"].get<std::size_t>(), calibrated->report["rms_px"].get<double>());
  return demo;
}

}  // namespace ignav::cli
