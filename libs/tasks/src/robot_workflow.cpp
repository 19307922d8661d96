// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/robot_workflow.hpp"

#include <cmath>
#include <condition_variable>
#include <mutex>
#include <numbers>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/registration/paired_point.hpp"
#include "ignav/streaming/robot_client.hpp"

namespace ignav::tasks {

AxisError axis_error(const Rigid3& T, const Trajectory& path) {
  const Eigen::Vector3d o = T.translation();
  const Eigen::Vector3d u = T.linear().col(2);
  const Eigen::Vector3d d = (path.target_lps_mm - path.entry_lps_mm).normalized();
  const auto off = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d rel = p - o;
    return (rel - rel.dot(u) * u).norm();
  };
  return {std::atan2(u.cross(d).norm(), std::abs(u.dot(d))) * 180 / std::numbers::pi, off(path.target_lps_mm), off(path.entry_lps_mm)};
}

nlohmann::json to_json(const AxisError& e) {
  return {{"angle_deg", e.angle_deg}, {"target_offset_mm", e.target_offset_mm}, {"entry_offset_mm", e.entry_offset_mm}};
}

std::string_view to_string(AlignPhase p) noexcept {
  switch (p) {
    case AlignPhase::idle: return "idle";
    case AlignPhase::aligning: return "aligning";
    case AlignPhase::reached: return "reached";
    case AlignPhase::failed: return "failed";
  }
  return "?";
}

namespace {

/// The registration's expected RMS error at `target`, from the matched beads and their FRE.
double predicted_tre(const HolderFound& h, std::span<const Eigen::Vector3d> model, const Eigen::Vector3d& target) {
  std::vector<Eigen::Vector3d> fixed;
  for (std::size_t m = 0; m < model.size(); ++m)
    if (h.match.correspondence[m] >= 0) fixed.push_back(h.match.T_candidates_model * model[m]);
  const double n = static_cast<double>(fixed.size());
  if (n < 3) return std::nan("");
  const double fle = h.match.rms_mm / std::sqrt(std::max(1e-9, 1.0 - 2.0 / n));  // <FRE^2> = (1 - 2/N) <FLE^2>
  auto tre = registration::predict_tre_mm(fixed, std::span(&target, 1), fle);
  return tre ? tre->front() : std::nan("");
}

std::vector<Eigen::Vector3d> workspace_box(const robot::NeedleRobotGeometry& g, const Rigid3& T_image_robot) {
  std::vector<Eigen::Vector3d> out;
  for (const double z : {g.z_lower_mm, g.z_upper_mm})
    for (const double y : {-g.travel_mm, g.travel_mm})
      for (const double x : {-g.travel_mm, g.travel_mm}) out.push_back(T_image_robot * Eigen::Vector3d(x, y, z));
  return out;
}

}  // namespace

struct RobotWorkflow::Impl {
  Volume ct;
  std::vector<Eigen::Vector3d> model;
  RobotWorkflowOptions options;
  robot::NeedleRobotGeometry geometry;  ///< the simulated robot's; the server checks its own limits again
  mutable std::mutex mutex;
  std::condition_variable finished;
  std::unique_ptr<streaming::igtl::RobotClient> client;
  std::optional<HolderRegistration> registered;
  RobotWorkflowState state;
  std::thread mover;

  [[nodiscard]] std::string address() const { return fmt::format("{}:{}", options.robot.host, options.robot.port); }

  Result<streaming::igtl::RobotClient*> connected() {
    if (client && client->connected()) return client.get();
    auto c = streaming::igtl::RobotClient::connect(options.robot.host, options.robot.port);
    if (!c) return fail(c.error(), fmt::format("the robot at {}: ", address()));
    client = std::move(*c);
    return client.get();
  }

  /// The holder's pose the robot streams, waited for a moment after connecting.
  Result<Rigid3> streamed_holder() const {
    for (int k = 0; k < 100; ++k) {
      if (auto pose = client->holder_pose()) return *pose;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return fail(Errc::timeout, fmt::format("the robot at {} streamed no NeedleHolderToRobot within 1 s", address()));
  }

  void move(PathCheck path) {
    const auto start = std::chrono::steady_clock::now();
    const auto end_with = [&](AlignPhase phase, std::string message, std::optional<AxisError> achieved = std::nullopt) {
      std::lock_guard lock(mutex);
      state.phase = phase;
      state.message = std::move(message);
      state.achieved = achieved;
      state.move_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      finished.notify_all();
    };
    if (auto c = client->request_control(); !c) return end_with(AlignPhase::failed, c.error().message);
    auto sent = client->align_to_path(path.entry_robot, path.target_robot);
    if (!sent) {
      (void)client->release_control();
      return end_with(AlignPhase::failed, sent.error().message);
    }
    {
      std::lock_guard lock(mutex);
      state.commanded = sent->joints;
    }
    auto reached = client->wait_until_reached(sent->joints, options.reach_tolerance_mm, options.move_timeout);
    if (!reached) {
      (void)client->stop();
      (void)client->release_control();
      return end_with(AlignPhase::failed, reached.error().message);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // a streamed pose from after the arrival
    auto now = streamed_holder();
    (void)client->release_control();
    if (!now) return end_with(AlignPhase::failed, now.error().message);
    const auto achieved = axis_error(registered->T_image_robot * *now, path.path);
    end_with(AlignPhase::reached,
             fmt::format("reached '{}': the axis {:.3f} deg and {:.3f} mm from the path at the target", path.path.label, achieved.angle_deg,
                         achieved.target_offset_mm),
             achieved);
  }
};

RobotWorkflow::RobotWorkflow(Volume ct, std::vector<Eigen::Vector3d> model, RobotWorkflowOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->ct = std::move(ct);
  impl_->model = std::move(model);
  impl_->options = std::move(options);
  impl_->state.address = impl_->address();
}

RobotWorkflow::~RobotWorkflow() {
  if (impl_->mover.joinable()) impl_->mover.join();
}

const Volume& RobotWorkflow::ct() const { return impl_->ct; }
const std::vector<Eigen::Vector3d>& RobotWorkflow::model() const { return impl_->model; }

Result<HolderRegistration> RobotWorkflow::detect() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->state.phase == AlignPhase::aligning) return fail(Errc::device, "the robot is moving: detect again once it has arrived");
  auto found = find_holder(impl_->ct, impl_->model, impl_->options.fiducials);
  if (!found) return std::unexpected(found.error());
  if (found->match.ambiguous && !impl_->options.accept_ambiguous)
    return fail(Errc::ill_conditioned, fmt::format("the beads' labelling is ambiguous (the best matches {} at {:.3f} mm RMS, another {} at {:.3f} mm): "
                                                   "the robot is not moved on a guess",
                                                   found->match.matched, found->match.rms_mm, found->match.second_best.matched,
                                                   found->match.second_best.rms_mm));
  auto client = impl_->connected();
  if (!client) return std::unexpected(client.error());
  auto status = (*client)->status();
  if (!status) return std::unexpected(status.error());
  if (status->state != robot::RobotState::enabled)
    return fail(Errc::device, fmt::format("the robot is {}: it must be enabled and resting where it was scanned", robot::to_string(status->state)));
  auto pose = impl_->streamed_holder();
  if (!pose) return std::unexpected(pose.error());
  HolderRegistration r;
  r.found = std::move(*found);
  r.T_image_holder = r.found.match.T_candidates_model;
  r.T_robot_holder_scan = *pose;
  r.T_image_robot = r.T_image_holder * pose->inverse();
  r.scan_joints = status->joints;
  r.workspace_lps_mm = workspace_box(impl_->geometry, r.T_image_robot);
  impl_->registered = r;
  impl_->state.message = fmt::format("{} of {} beads matched, {:.3f} mm RMS", r.found.match.matched, impl_->model.size(), r.found.match.rms_mm);
  return r;
}

Result<PathCheck> RobotWorkflow::check(const Trajectory& path) const {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->registered) return fail(Errc::invalid_argument, "detect the holder first: the path needs the robot's registration");
  PathCheck c;
  c.path = path;
  const Rigid3 T_robot_image = impl_->registered->T_image_robot.inverse();
  c.entry_robot = T_robot_image * path.entry_lps_mm;
  c.target_robot = T_robot_image * path.target_lps_mm;
  auto a = robot::align_to_path(impl_->geometry, c.entry_robot, c.target_robot);
  if (!a) return fail(a.error(), fmt::format("'{}': ", path.label));
  c.alignment = *a;
  c.predicted_tre_mm = predicted_tre(impl_->registered->found, impl_->model, path.target_lps_mm);
  return c;
}

Result<PathCheck> RobotWorkflow::align(const Trajectory& path) {
  auto c = check(path);
  if (!c) return c;
  std::lock_guard lock(impl_->mutex);
  if (impl_->state.phase == AlignPhase::aligning) return fail(Errc::device, "the robot is already aligning: wait, or stop it");
  if (!c->alignment.reachable) return fail(Errc::device, fmt::format("'{}' is out of the robot's reach: {}", path.label, c->alignment.reason));
  if (impl_->mover.joinable()) impl_->mover.join();
  impl_->state.phase = AlignPhase::aligning;
  impl_->state.message = fmt::format("aligning to '{}'", path.label);
  impl_->state.aligning = *c;
  impl_->state.commanded.reset();
  impl_->state.achieved.reset();
  impl_->mover = std::thread([this, path = *c] { impl_->move(path); });
  return c;
}

RobotWorkflowState RobotWorkflow::wait() {
  {
    std::unique_lock lock(impl_->mutex);
    impl_->finished.wait(lock, [&] { return impl_->state.phase != AlignPhase::aligning; });
  }
  if (impl_->mover.joinable()) impl_->mover.join();
  return state();
}

Result<Rescan> RobotWorkflow::rescan() {
  if (!impl_->options.scanner) return fail(Errc::not_found, "no scanner: rescan is for the simulated robot (ignav robot demo)");
  std::optional<PathCheck> path;
  robot::Joints joints{};
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->state.phase == AlignPhase::aligning) return fail(Errc::device, "the robot is moving: rescan once it has arrived");
    if (!impl_->state.aligning) return fail(Errc::invalid_argument, "align the robot first: the rescan shows the axis against the path aligned to");
    path = impl_->state.aligning;
  }
  auto client = impl_->connected();
  if (!client) return std::unexpected(client.error());
  auto status = (*client)->status();
  if (!status) return std::unexpected(status.error());
  if (status->state == robot::RobotState::moving) return fail(Errc::device, "the robot is moving: rescan it at rest");
  joints = status->joints;
  auto ct = impl_->options.scanner(joints);
  if (!ct) return std::unexpected(ct.error());
  auto found = find_holder(*ct, impl_->model, impl_->options.fiducials);
  if (!found) return fail(found.error(), "the rescan: ");
  Rescan out;
  out.joints = joints;
  out.axis = axis_error(found->match.T_candidates_model, path->path);
  out.found = std::move(*found);
  out.ct = std::move(*ct);
  return out;
}

RobotWorkflowState RobotWorkflow::state() const {
  std::lock_guard lock(impl_->mutex);
  RobotWorkflowState s = impl_->state;
  s.connected = impl_->client && impl_->client->connected();
  if (s.connected) {
    if (auto st = impl_->client->streamed_status()) {
      s.robot_state = st->state;
      s.joints = st->joints;
    }
    if (auto pose = impl_->client->holder_pose(); pose && impl_->registered) s.T_image_holder_live = impl_->registered->T_image_robot * *pose;
  }
  return s;
}

}  // namespace ignav::tasks
