// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/demo/worlds.hpp"

#include <algorithm>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/sim/optical_tools.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/sim/simulated_tracker_source.hpp"
#include "ignav/tracking/detection.hpp"

namespace ignav::demo {
namespace {

constexpr const char* kScriptedRegistration = "pivot calibration, then paired-point registration on the planned fiducials (scripted session)";

/// A card facing the camera (its z towards the lens) at p_camera, tilted a little.
Rigid3 facing_camera(const Eigen::Vector3d& p_camera, const Eigen::Vector3d& tilt) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0)) * so3_exp(tilt);
  T.translation() = p_camera;
  return T;
}

/// The pointer touring the plan's targets, trajectories' targets and fiducials (or points around
/// the CT's centre) with a 3 s hold at each, for ever.
Result<std::shared_ptr<const sim::Motion>> touring_motion(const Volume& ct, const Plan& plan, const Rigid3& T_tracker_image,
                                                          const Eigen::Vector3d& p_tool_tip) {
  const Eigen::Vector3d centre = ct.centre_lps_mm();
  std::vector<Eigen::Vector3d> stops;
  for (const auto& t : plan.targets) stops.push_back(t.p_lps_mm);
  for (const auto& t : plan.trajectories) stops.push_back(t.target_lps_mm);
  for (const auto& f : plan.fiducials) stops.push_back(f.p_lps_mm);
  if (stops.empty()) stops = {centre, centre + Eigen::Vector3d(20, 0, 0), centre + Eigen::Vector3d(0, 20, 10)};
  sim::DwellMotionOptions d;
  for (const auto& p : stops) d.points_tracker.push_back(T_tracker_image * p);
  d.p_tool_tip = p_tool_tip;
  d.axis_tracker = Eigen::Vector3d(0.25, 0.1, -1).normalized();  // leaning a little, handle towards the tracker
  d.dwell_s = 3.0;
  d.transit_s = 2.0;
  auto tour = sim::dwell_motion(d);
  if (!tour) return std::unexpected(tour.error());
  return sim::looped(std::shared_ptr<const sim::Motion>(std::move(*tour)));
}

/// Checkerboard views rendered by the simulated webcam, detected and calibrated, with the error
/// of fx and cx against the simulation's camera.
struct WebcamCalibration {
  io::CameraIntrinsics intrinsics;
  navigation::ScriptStatus::CameraCheck check;
};

Result<WebcamCalibration> calibrate_simulated_webcam(const sim::PinholeCamera& camera, int views = 12, std::uint32_t seed = 5) {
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
  out.check = {.views = found.size(),
               .views_rendered = static_cast<std::size_t>(rendered),
               .board = fmt::format("checkerboard {}x{} inner corners, {:g} mm squares", kCols, kRows, kSquare),
               .rms_px = result->rms_px,
               .fx_px = result->K(0, 0),
               .fx_error_percent = 100.0 * (result->K(0, 0) - camera.fx) / camera.fx,
               .cx_error_px = result->K(0, 2) - camera.cx,
               .cy_error_px = result->K(1, 2) - camera.cy,
               .seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()};
  return out;
}

}  // namespace

Result<World> optical_world(const Volume& ct, const Plan& plan, const WorldOptions& options) {
  // The CT's centre 1 m in front of the tracker, its superior side facing it; the reference
  // clamped beside the region of interest; the keyboard flat on the side away from it.
  const Eigen::Vector3d centre = ct.centre_lps_mm();
  const Rigid3 T_tracker_image = sim::volume_facing_device(ct, 1000.0);
  Rigid3 T_image_reference = Rigid3::Identity();
  T_image_reference.translation() = centre + Eigen::Vector3d(-70, -60, 40);
  Rigid3 T_image_keyboard = Rigid3::Identity();
  T_image_keyboard.translation() = centre + Eigen::Vector3d(90, -60, 40);

  World w;
  std::shared_ptr<const sim::Motion> pointer_motion;
  if (options.scripted) {
    auto session = demo_motion(plan, T_tracker_image, sim::kStylusTip);
    if (!session) return std::unexpected(session.error());
    pointer_motion = session->motion;
    w.script = ScriptSetup{session->timeline, session->gate, T_image_reference, sim::kStylusTip, std::nullopt};
  } else {
    auto tour = touring_motion(ct, plan, T_tracker_image, sim::kStylusTip);
    if (!tour) return std::unexpected(tour.error());
    pointer_motion = std::move(*tour);
  }
  w.pointer_motion = std::make_shared<sim::TouchableMotion>(pointer_motion, sim::kStylusTip);
  w.T_tracker_keyboard = T_tracker_image * T_image_keyboard;
  std::vector<sim::SimulatedTool> tools{{FrameId{options.pointer}, sim::kStylusMarkers, w.pointer_motion},
                                        {FrameId{options.reference}, sim::kReferenceMarkers, sim::static_motion(T_tracker_image * T_image_reference, 1e9)}};
  if (options.keyboard) tools.push_back({FrameId{options.keyboard->name}, sim::kKeyboardMarkers, sim::static_motion(w.T_tracker_keyboard, 1e9)});

  sim::SimulatedTrackerOptions o;
  o.rate_hz = options.rate_hz;
  o.fle = sim::FleModel{Eigen::Vector3d(0.1, 0.1, 0.25)};
  o.dropout_probability = options.dropout_probability;
  o.working_volume = sim::WorkingVolume{};  // a Polaris-like cone: the page shows it with the tools in it
  w.working_volume = o.working_volume;
  w.tracker = std::make_unique<sim::SimulatedTrackerSource>(std::move(tools), o, sim::SimulatedSourceOptions{.realtime = true, .end_after_s = std::nullopt});
  w.setup.pointer = FrameId{options.pointer};
  w.setup.reference = FrameId{options.reference};
  w.description = fmt::format("simulated optical tracker ({:g} Hz, FLE 0.1/0.1/0.25 mm)", options.rate_hz);
  if (options.scripted) {
    w.registration_source = kScriptedRegistration;  // the scripted session learns the tip and the registration itself
  } else {
    w.setup.p_pointer_tip = sim::kStylusTip;
    w.setup.T_image_reference = T_image_reference;
    w.registration_source = "simulation truth";
    w.tip_known = w.registered = true;
  }
  return w;
}

Result<World> webcam_world(const Volume& ct, const Plan& plan, const std::filesystem::path& tools_path, const WorldOptions& options) {
  auto tools = io::read_tool_definitions(tools_path);
  if (!tools) return std::unexpected(tools.error());
  const auto has = [&](const std::string& name) { return std::any_of(tools->begin(), tools->end(), [&](const io::ToolDefinition& t) { return t.name == name; }); };
  if (!has(options.pointer) || !has(options.reference))
    return fail(Errc::not_found, fmt::format("{}: the webcam demo needs the tools '{}' and '{}'", tools_path.string(), options.pointer, options.reference));
  if (options.keyboard) tools->push_back(*options.keyboard);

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
  World w;
  std::shared_ptr<const sim::Motion> pointer_motion;
  if (options.scripted) {
    auto session = demo_motion(plan, T_camera_image, tip);
    if (!session) return std::unexpected(session.error());
    pointer_motion = session->motion;
    w.script = ScriptSetup{session->timeline, session->gate, T_camera_image.inverse() * T_camera_reference, tip, calibrated->check};
  } else {
    auto tour = touring_motion(ct, plan, T_camera_image, tip);
    if (!tour) return std::unexpected(tour.error());
    pointer_motion = std::move(*tour);
  }
  w.pointer_motion = std::make_shared<sim::TouchableMotion>(pointer_motion, tip);

  sim::SimulatedSceneOptions scene;
  scene.reference = options.reference;
  scene.realtime = true;
  scene.rate_hz = 30.0;
  scene.render.supersampling = 2;
  scene.motions[options.pointer] = w.pointer_motion;
  scene.motions[options.reference] = sim::static_motion(T_camera_reference, 1e9);
  if (options.keyboard) scene.motions[options.keyboard->name] = sim::static_motion(T_camera_keyboard, 1e9);
  auto source = sim::SimulatedCameraSource::create(camera, *tools, scene);
  if (!source) return std::unexpected(source.error());
  tracking::MarkerTrackerOptions tracker_options;
  tracker_options.reference = options.reference;
  tracker_options.filter = tracking::OneEuroOptions{};  // a webcam's poses jitter: smoothed, as ignav track --filter does
  auto marker_tracker = tracking::MarkerTracker::create(*tools, calibrated->intrinsics, tracker_options);
  if (!marker_tracker) return std::unexpected(marker_tracker.error());

  auto camera_tracker = std::make_unique<tracking::CameraTracker>(std::move(*source), std::move(*marker_tracker));
  w.camera = camera_tracker.get();
  w.tracker = std::move(camera_tracker);
  w.setup.pointer = FrameId{options.pointer};
  w.setup.reference = FrameId{""};  // the camera tracker reports poses relative to the reference
  w.T_tracker_keyboard = T_camera_keyboard;
  w.description = fmt::format("simulated webcam ({}x{}, 30 Hz), calibrated on {} checkerboard views (RMS {:.2f} px), printed markers", camera.width,
                              camera.height, calibrated->check.views, calibrated->check.rms_px);
  if (options.scripted) {
    w.registration_source = kScriptedRegistration;
  } else {
    w.setup.p_pointer_tip = tip;
    w.setup.T_image_reference = T_camera_image.inverse() * T_camera_reference;
    w.registration_source = "simulation truth";
    w.tip_known = w.registered = true;
  }
  // A webcam's poses are a few times noisier than an optical tracker's: its pivot fit and the
  // touches' spread are judged accordingly.
  w.workflow.max_pivot_rms_mm = 3.0;
  w.workflow.dwell.radius_mm = 3.0;
  w.workflow.max_touch_mismatch_mm = 6.0;
  w.workflow.min_fle_mm = 0.5;  // the webcam demo's FRE of 0.43 mm on 7 touches implies an FLE of about 0.5 mm
  return w;
}

WorldControls::WorldControls(const World& world, std::optional<io::ToolDefinition> keyboard)
    : pointer_(world.setup.pointer), pointer_motion_(world.pointer_motion), T_tracker_keyboard_(world.T_tracker_keyboard), keyboard_(std::move(keyboard)) {}

namespace {
std::int64_t until(std::chrono::duration<double> d) {
  return (Clock::now() + std::chrono::duration_cast<Clock::duration>(d)).time_since_epoch().count();
}
}  // namespace

void WorldControls::occlude(std::chrono::duration<double> d) { occluded_until_ns_ = until(d); }
void WorldControls::freeze(std::chrono::duration<double> d) { frozen_until_ns_ = until(d); }
bool WorldControls::frozen() const { return Clock::now().time_since_epoch().count() < frozen_until_ns_; }

Result<void> WorldControls::touch(const std::string& hotspot, std::chrono::duration<double> d) {
  if (!keyboard_ || !pointer_motion_) return fail(Errc::invalid_argument, "this session has no virtual keyboard to touch");
  const auto h = std::find_if(keyboard_->hotspots.begin(), keyboard_->hotspots.end(), [&](const auto& k) { return k.name == hotspot; });
  if (h == keyboard_->hotspots.end()) return fail(Errc::not_found, fmt::format("the keyboard has no hotspot '{}'", hotspot));
  pointer_motion_->touch(T_tracker_keyboard_ * h->p_tool_mm, d.count());
  return {};
}

void WorldControls::apply(TrackingFrame& frame) const {
  if (Clock::now().time_since_epoch().count() >= occluded_until_ns_) return;
  for (auto& t : frame.tools)
    if (t.tool == pointer_) t.status = ToolStatus::missing;
}

}  // namespace ignav::demo
