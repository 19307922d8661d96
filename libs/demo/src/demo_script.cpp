// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/demo/demo_script.hpp"

#include <algorithm>
#include <vector>

#include <Eigen/Geometry>
#include <fmt/format.h>

namespace ignav::demo {

Result<DemoMotion> demo_motion(const Plan& plan, const Rigid3& T_tracker_image, const Eigen::Vector3d& p_tool_tip) {
  if (plan.fiducials.size() < 3) return fail(Errc::invalid_argument, fmt::format("the demo's plan has {} fiducials; registration needs 3 or more", plan.fiducials.size()));
  const Eigen::Vector3d toward_tracker(0.2, 0.1, -1);
  DemoMotion out;
  // 1. Pivoting in a divot above the phantom's first fiducial.
  sim::PivotMotionOptions pivot;
  pivot.p_tracker_pivot = T_tracker_image * (plan.fiducials.front().p_lps_mm + Eigen::Vector3d(0, -40, 0));
  pivot.p_tool_tip = p_tool_tip;
  pivot.axis_tracker = toward_tracker.normalized();
  pivot.duration_s = out.timeline.pivot_s;
  pivot.period_s = 4.0;
  // 2. Holding the tip still on each fiducial in turn.
  const auto visit = [&](const std::vector<Eigen::Vector3d>& points_image, double dwell_s, double transit_s, std::uint32_t seed) {
    sim::DwellMotionOptions o;
    for (const auto& p : points_image) o.points_tracker.push_back(T_tracker_image * p);
    o.p_tool_tip = p_tool_tip;
    o.axis_tracker = toward_tracker.normalized();
    o.dwell_s = dwell_s;
    o.transit_s = transit_s;
    o.tremor_mm = 0.15;
    o.seed = seed;
    return sim::dwell_motion(o);
  };
  std::vector<Eigen::Vector3d> fiducials;
  for (const auto& f : plan.fiducials) fiducials.push_back(f.p_lps_mm);
  // Each hold is 3 s, three times what a capture needs, so that a loaded machine that delivers the
  // frames late and few is still likely to see a whole hold on every fiducial.
  auto touches = visit(fiducials, 3.0, 1.5, 1);
  if (!touches) return std::unexpected(touches.error());
  // 3. Touring the targets, then the path's target, for ever.
  std::vector<Eigen::Vector3d> stops;
  for (const auto& t : plan.targets) stops.push_back(t.p_lps_mm);
  for (const auto& t : plan.trajectories) {
    stops.push_back(t.entry_lps_mm);
    stops.push_back(t.target_lps_mm);
  }
  auto touring = visit(stops.empty() ? fiducials : stops, 3.0, 2.5, 2);
  if (!touring) return std::unexpected(touring.error());
  std::shared_ptr<const sim::Motion> touches_motion(std::move(*touches));
  out.timeline.registration_end_s = out.timeline.pivot_s + touches_motion->duration_s();
  out.gate = std::make_shared<sim::HeldMotion>(sim::sequence(std::vector<std::shared_ptr<const sim::Motion>>{
      std::shared_ptr<const sim::Motion>(sim::pivot_motion(pivot)), touches_motion,
      sim::looped(std::shared_ptr<const sim::Motion>(std::move(*touring)))}));
  out.motion = out.gate;
  return out;
}

DemoScript::DemoScript(Plan plan, ScriptSetup setup, std::shared_ptr<navigation::Workflow> workflow)
    : plan_(std::move(plan)), setup_(std::move(setup)), workflow_(std::move(workflow)) {}

void DemoScript::begin() {
  std::lock_guard lock(mutex_);
  if (begun_) return;
  begun_ = true;
  if (setup_.gate) setup_.gate->start();
}

void DemoScript::before_frame(double t_session_s) {
  std::lock_guard lock(mutex_);
  if (!begun_) return;
  if (!t0_) t0_ = t_session_s;
  const double t_s = t_session_s - *t0_;
  const auto failed = [&](std::string why) {
    phase_ = Phase::failed;
    failure_ = std::move(why);
  };
  switch (phase_) {
    case Phase::start:
      if (auto ok = workflow_->start_pivot(); !ok) return failed(ok.error().message);
      phase_ = Phase::pivot;
      return;
    case Phase::pivot: {
      if (t_s < setup_.timeline.pivot_s) return;
      if (auto ok = workflow_->finish_pivot(); !ok) return failed(ok.error().message);
      const auto s = workflow_->status();
      if (s.pivot.state != navigation::StepState::done) return failed(s.pivot.message);
      if (auto ok = workflow_->start_registration(); !ok) return failed(ok.error().message);
      phase_ = Phase::registration;
      return;
    }
    case Phase::registration: {
      const auto s = workflow_->status();
      if (s.registration.state == navigation::StepState::done) {
        phase_ = Phase::navigation;
        // The tour starts at the first target: check the accuracy there.
        const auto targets = target_points(plan_);
        if (!targets.empty()) (void)workflow_->start_accuracy(targets.front().label);
        return;
      }
      if (s.registration.state == navigation::StepState::refused) return failed(s.registration.message);
      if (t_s > setup_.timeline.registration_end_s + 2.0) {
        // Some touches were missed: register on those made, if they are enough.
        if (auto ok = workflow_->accept_registration(); !ok)
          return failed(fmt::format("the touches ended without enough captures: {}", ok.error().message));
      }
      return;
    }
    case Phase::navigation:
    case Phase::failed: return;
  }
}

navigation::ScriptStatus DemoScript::status() const {
  std::lock_guard lock(mutex_);
  navigation::ScriptStatus out;
  out.phase = !begun_ ? "waiting" : phase_ == Phase::start || phase_ == Phase::pivot ? "pivot"
              : phase_ == Phase::registration                  ? "registration"
              : phase_ == Phase::navigation                    ? "navigation"
                                                               : "failed";
  out.failure = failure_;
  out.pivot_s = setup_.timeline.pivot_s;
  out.registration_end_s = setup_.timeline.registration_end_s;
  out.camera = setup_.camera;
  const auto s = workflow_->status();
  if (s.p_pointer_tip) out.true_tip_error_mm = (*s.p_pointer_tip - setup_.truth_tip).norm();
  if (s.T_image_reference) {
    // The true error at each target: where the registration puts the point the truth puts there.
    out.true_target_errors.emplace();
    for (const auto& t : target_points(plan_)) {
      const Eigen::Vector3d through_estimate = *s.T_image_reference * (setup_.truth_T_image_reference.inverse() * t.p_lps_mm);
      out.true_target_errors->push_back({t.label, (through_estimate - t.p_lps_mm).norm()});
    }
  }
  return out;
}

std::string DemoScript::summary() const {
  const auto st = status();
  const auto w = workflow_->status();
  std::string out = fmt::format("demo summary: phase {}", st.phase);
  if (st.camera)
    out += fmt::format("; camera calibrated on {} views, RMS {:.2f} px, fx error {:+.2f} %", st.camera->views, st.camera->rms_px, st.camera->fx_error_percent);
  if (w.pivot.result)
    out += fmt::format("; pivot RMS {:.2f} mm over {} poses, true tip error {:.2f} mm", w.pivot.result->rms_mm, w.pivot.result->poses_used,
                       st.true_tip_error_mm.value_or(-1.0));
  if (w.registration.state == navigation::StepState::done && w.registration.fre_mm) {
    double worst = 0;
    for (const auto& t : st.true_target_errors.value_or(std::vector<navigation::ScriptStatus::TargetTruth>{})) worst = std::max(worst, t.true_tre_mm);
    out += fmt::format("; FRE {:.2f} mm, true TRE max {:.2f} mm", *w.registration.fre_mm, worst);
  }
  for (const auto& c : w.accuracy.checks) out += fmt::format("; accuracy check {} {:.2f} mm", c.label, c.error_mm);
  return out;
}

}  // namespace ignav::demo
