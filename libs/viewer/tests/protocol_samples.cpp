// SPDX-License-Identifier: BSD-3-Clause
#include "protocol_samples.hpp"

#include "ignav/viewer/protocol.hpp"

namespace ignav::viewer::testing {
namespace {

namespace nav = navigation;

nav::WorkflowStatus full_workflow() {
  nav::WorkflowStatus w;
  w.active = nav::Step::registration;
  w.tip_known = w.registered = true;
  w.registered_by = "paired points";
  w.pivot.state = nav::StepState::done;
  w.pivot.poses = 240;
  w.pivot.rotation_span_deg = 48;
  w.pivot.seconds = 8;
  w.pivot.result = calibration::PivotCalibration{};
  w.pivot.result->rms_mm = 0.4;
  w.pivot.result->poses_used = 230;
  w.registration.state = nav::StepState::running;
  w.registration.current = 1;
  w.registration.hold_progress = 0.5;
  w.registration.fiducials = {{"F-1", Eigen::Vector3d(1, 2, 3), 0.1, 0.3}, {"F-2", std::nullopt, 0, 0}};
  w.registration.fre_mm = 0.4;
  w.registration.fle_estimate_mm = 0.3;
  w.registration.targets = {{"T-1", 0.5}};
  w.registration.warnings = {"the fiducials lie close to a line"};
  w.registration.rejected_touches = 1;
  w.registration.message = "touch F-2";
  w.surface.state = nav::StepState::done;
  w.surface.model_available = true;
  w.surface.samples = 900;
  w.surface.points = 300;
  w.surface.coverage = 0.31;
  w.surface.search_progress = 1.0;
  w.surface.result = registration::GoIcpResult{};
  w.surface.result->rms_mm = 0.6;
  w.accuracy.state = nav::StepState::done;
  w.accuracy.label = "T-1";
  w.accuracy.checks = {{"T-1", Eigen::Vector3d(0.1, -0.2, 0.3), 0.37}};
  return w;
}

nav::ScriptStatus full_script() {
  nav::ScriptStatus s;
  s.phase = "failed";
  s.failure = "the touches ended without enough captures";
  s.pivot_s = 8;
  s.registration_end_s = 40;
  s.true_tip_error_mm = 0.3;
  s.true_target_errors = std::vector<nav::ScriptStatus::TargetTruth>{{"T-1", 0.6}};
  s.camera = nav::ScriptStatus::CameraCheck{12, 14, "checkerboard 9x6", 0.2, 610, 0.4, 0.5, -0.3, 1.2};
  return s;
}

nav::ViewState full_state() {
  nav::ViewState v;
  v.seq = 7;
  v.visibility = nav::Visibility::ok;
  v.age = std::chrono::milliseconds(12);
  v.frame_wall_ms = 1.7e12;
  v.tools = {{"Stylus", ToolStatus::ok, Eigen::Vector3d(1, 2, 3)}, {"Reference", ToolStatus::missing, std::nullopt}};
  v.tools_frame = "Tracker";
  v.tip_lps_mm = {10, 20, 30};
  v.pointing_lps = {0, 0, -1};
  v.targets = {{"T-1", {12.5, Eigen::Vector3d(1, 2, 3)}}};
  v.trajectories = {{"P-1", {20, 15, 2, 0.1, Eigen::Vector3d(0, 1, 0)}}};
  v.workflow = full_workflow();
  v.keyboard = nav::KeyboardStatus{"Next", 0.4, nav::KeyPress{"Next", "registration.skip", 3, "ok"}};
  v.script = full_script();
  return v;
}

/// A live session's state: the pointer seen, but the tip not calibrated yet.
nlohmann::json unregistered_state() {
  Plan plan;
  plan.fiducials = {{"F-1", {0, 0, 0}}, {"F-2", {50, 0, 0}}, {"F-3", {0, 50, 0}}};
  plan.targets = {{"T-1", {10, 10, 10}}};
  nav::SessionOptions options;
  nav::Session session(plan, options);
  const auto now = Clock::now();
  (void)session.on_frame({now, FrameId{"Tracker"}, {{FrameId{"Stylus"}, Rigid3::Identity(), ToolStatus::ok, 0}, {FrameId{"Reference"}, Rigid3::Identity(), ToolStatus::ok, 0}}});
  return state_message(session.state(now), "tracking", "");
}

}  // namespace

tasks::HolderRegistration full_registration() {
  tasks::HolderRegistration r;
  r.found.detection.beads = {{Eigen::Vector3d(1, 2, 3), 9000, 12, 0.02, true}, {Eigen::Vector3d(4, 5, 6), 2500, 5, 0.04, false}};
  r.found.match.correspondence = {0, 1, -1};
  r.found.match.matched = 2;
  r.found.match.rms_mm = 0.03;
  r.found.match.second_best.matched = 1;
  r.found.match.second_best.rms_mm = 0.3;
  r.found.warnings = {"1 of the model's 3 points fall outside the scanned volume"};
  r.found.outside_volume = 1;
  r.scan_joints = {0, 1, 2, 3};
  for (int k = 0; k < 8; ++k) r.workspace_lps_mm.emplace_back(k, 2 * k, 3 * k);
  return r;
}

tasks::PathCheck full_check() {
  tasks::PathCheck c;
  c.path = {"Path-1", {0, 0, 30}, {1, 2, -40}};
  c.alignment.joints = {1, 2, 3, 4};
  c.alignment.reachable = false;
  c.alignment.reason = "x2 is 23.00 mm, 4.00 mm beyond its 19 mm travel";
  c.alignment.residual_angle_rad = 0.01;
  c.alignment.residual_offset_mm = 2.5;
  c.predicted_tre_mm = 0.02;
  return c;
}

tasks::RobotWorkflowState full_robot_state() {
  tasks::RobotWorkflowState s;
  s.address = "127.0.0.1:18945";
  s.connected = true;
  s.robot_state = robot::RobotState::moving;
  s.joints = {1, 2, 3, 4};
  s.T_image_holder_live = Rigid3::Identity();
  s.phase = tasks::AlignPhase::aligning;
  s.message = "aligning to 'Path-1'";
  s.aligning = full_check();
  s.commanded = robot::Joints{1, 2, 3, 4};
  s.achieved = tasks::AxisError{0.01, 0.02, 0.03};
  s.move_seconds = 1.5;
  return s;
}

tasks::XrayWorkflowState full_xray_state() {
  tasks::XrayWorkflowState s;
  s.phase = tasks::XrayPhase::done;
  s.search = xray::SearchProgress{4, 2, 3, 0, 1, 2400, 0.71, Rigid3::Identity()};
  s.history = {{tasks::XrayPhase::patient, *s.search}, {tasks::XrayPhase::component, *s.search}};
  s.revision = 9;
  s.T_carm_component = Rigid3(Eigen::Translation3d(1, 2, 3));
  s.seconds = 17.5;
  s.result = {{"seconds", 17.5}, {"evaluations", 2400}, {"similarity", {{"mean", 0.71}}},
              {"component", {{"similarity", {{"mean", 0.5}}}, {"seconds", 6.0}}}};
  return s;
}

tasks::Rescan full_rescan() {
  tasks::Rescan r;
  r.joints = {1, 2, 3, 4};
  r.found = full_registration().found;
  r.axis = {0.04, 0.02, 0.01};
  return r;
}

std::vector<Sample> protocol_samples() {
  Plan plan;
  plan.fiducials = {{"F-1", {1, 2, 3}}};
  plan.targets = {{"T-1", {4, 5, 6}}};
  plan.trajectories = {{"P-1", {0, 0, 0}, {4, 5, 6}}};
  return {{"shown", "NavState", state_message(full_state(), "tracking", "a frame came late")},
          {"unregistered", "NavState", unregistered_state()},
          {"workflow", "WorkflowStatus", workflow_json(full_workflow())},
          {"demo", "DemoStatus", script_json(full_script())},
          {"plan", "Plan", plan_to_json(plan)},
          {"robot_detection", "RobotDetection", robot_detection_json(full_registration(), 3, 12, 64)},
          {"path_check", "PathCheck", path_check_json(full_check())},
          {"robot_state", "RobotPageState", robot_state_json(full_robot_state())},
          {"robot_idle", "RobotPageState", robot_state_json(tasks::RobotWorkflowState{})},
          {"robot_rescan", "RobotRescan", rescan_json(full_rescan())},
          {"xray_state", "XrayPageState", xray_state_json(full_xray_state())},
          {"xray_loaded", "XrayPageState", xray_state_json(tasks::XrayWorkflowState{})},
          {"refusal", "ErrorMessage", nlohmann::json::parse(error_message("pivot.finish", "too few poses"))}};
}

}  // namespace ignav::viewer::testing
