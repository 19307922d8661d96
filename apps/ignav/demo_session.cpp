// SPDX-License-Identifier: BSD-3-Clause
#include "demo_session.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/calibration/pivot.hpp"
#include "ignav/registration/dwell.hpp"
#include "ignav/registration/paired_point.hpp"
#include "cli.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

/// Motions one after another; the last plays on (it should last for ever).
class SequenceMotion final : public sim::Motion {
 public:
  explicit SequenceMotion(std::vector<std::shared_ptr<const sim::Motion>> parts) : parts_(std::move(parts)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override {
    for (std::size_t i = 0; i + 1 < parts_.size(); ++i) {
      if (t_s < parts_[i]->duration_s()) return parts_[i]->T_tracker_tool(t_s);
      t_s -= parts_[i]->duration_s();
    }
    return parts_.back()->T_tracker_tool(t_s);
  }
  [[nodiscard]] double duration_s() const override { return 1e9; }

 private:
  std::vector<std::shared_ptr<const sim::Motion>> parts_;
};

/// A tour that starts again at its end.
class Looped final : public sim::Motion {
 public:
  explicit Looped(std::shared_ptr<const sim::Motion> inner) : inner_(std::move(inner)) {}
  [[nodiscard]] Rigid3 T_tracker_tool(double t_s) const override {
    const double d = inner_->duration_s();
    return inner_->T_tracker_tool(d > 0 ? std::fmod(std::max(0.0, t_s), d) : 0.0);
  }
  [[nodiscard]] double duration_s() const override { return 1e9; }

 private:
  std::shared_ptr<const sim::Motion> inner_;
};

}  // namespace

std::shared_ptr<const sim::Motion> looped(std::shared_ptr<const sim::Motion> motion) { return std::make_shared<Looped>(std::move(motion)); }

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
  auto touches = visit(fiducials, 2.0, 1.5, 1);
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
  out.motion = std::make_shared<SequenceMotion>(std::vector<std::shared_ptr<const sim::Motion>>{
      std::shared_ptr<const sim::Motion>(sim::pivot_motion(pivot)), touches_motion,
      looped(std::shared_ptr<const sim::Motion>(std::move(*touring)))});
  return out;
}

DemoScript::DemoScript(Plan plan, DemoTimeline timeline, std::shared_ptr<SharedSetup> setup, Rigid3 truth_T_image_reference,
                       Eigen::Vector3d truth_tip)
    : plan_(std::move(plan)), timeline_(timeline), setup_(std::move(setup)), truth_T_image_reference_(truth_T_image_reference), truth_tip_(truth_tip) {}

void DemoScript::observe(const TrackingFrame& frame, double t_s) {
  const auto [setup, ready] = setup_->get();
  std::unique_lock lock(mutex_);
  const ToolPose* pointer = navigation::find_tool(frame, setup.pointer);
  const ToolPose* reference = navigation::find_tool(frame, setup.reference);
  const bool seen = pointer && reference && pointer->status == ToolStatus::ok && reference->status == ToolStatus::ok;
  const Rigid3 T_reference_pointer = seen ? Rigid3(reference->T_tracker_tool.inverse() * pointer->T_tracker_tool) : Rigid3::Identity();
  if (phase_ == Phase::pivot) {
    if (t_s < timeline_.pivot_s) {
      if (seen) pivot_poses_.push_back(T_reference_pointer);
      return;
    }
    lock.unlock();
    finish_pivot();
    lock.lock();
  }
  if (phase_ == Phase::registration) {
    if (t_s < timeline_.registration_end_s) {
      if (seen) {
        touch_poses_.push_back(T_reference_pointer);
        touch_times_.push_back(t_s);
      }
      return;
    }
    lock.unlock();
    finish_registration();
  }
}

void DemoScript::finish_pivot() {
  std::lock_guard lock(mutex_);
  auto result = calibration::calibrate_pivot(pivot_poses_);
  if (!result) {
    phase_ = Phase::failed;
    failure_ = fmt::format("pivot calibration refused the data: {}", result.error().message);
    pivot_ = {{"state", "failed"}, {"text", failure_}};
    return;
  }
  setup_->set_tip(result->p_tool_tip);
  pivot_ = {{"state", "done"},
            {"p_tool_tip_mm", json_xyz(result->p_tool_tip)},
            {"rms_mm", result->rms_mm},
            {"poses_used", result->poses_used},
            {"rotation_span_deg", result->rotation_span_deg},
            {"true_tip_error_mm", (result->p_tool_tip - truth_tip_).norm()}};
  phase_ = Phase::registration;
}

void DemoScript::finish_registration() {
  std::lock_guard lock(mutex_);
  const auto [setup, ready] = setup_->get();
  std::vector<Eigen::Vector3d> tips;
  for (const auto& T : touch_poses_) tips.push_back(T * setup.p_pointer_tip);
  auto dwells = registration::find_dwells(tips, touch_times_, {.radius_mm = 2.0, .min_duration_s = 1.0});
  const auto fail_with = [&](std::string why) {
    phase_ = Phase::failed;
    failure_ = std::move(why);
    registration_ = {{"state", "failed"}, {"text", failure_}};
  };
  if (!dwells) return fail_with(fmt::format("finding the touches failed: {}", dwells.error().message));
  if (dwells->size() != plan_.fiducials.size())
    return fail_with(fmt::format("{} still touches were found for {} planned fiducials; touch each one once and hold still 1 s", dwells->size(),
                                 plan_.fiducials.size()));
  std::vector<Eigen::Vector3d> fixed, moving, targets;
  for (std::size_t i = 0; i < plan_.fiducials.size(); ++i) {
    fixed.push_back(plan_.fiducials[i].p_lps_mm);
    moving.push_back((*dwells)[i].mean_mm);
  }
  auto reg = registration::register_paired_points(fixed, moving);
  if (!reg) return fail_with(fmt::format("registration failed: {}", reg.error().message));
  setup_->set_registration(reg->T_fixed_moving);
  for (const auto& t : plan_.targets) targets.push_back(t.p_lps_mm);
  for (const auto& t : plan_.trajectories) targets.push_back(t.target_lps_mm);
  const double fle = std::max(reg->fle_estimate_mm, 1e-6);
  auto predicted = registration::predict_tre_mm(fixed, targets, fle);
  json per_target = json::array();
  std::size_t k = 0;
  auto add = [&](const std::string& label, const Eigen::Vector3d& p) {
    // The true error at the target: where the registration puts the point the truth puts there.
    const Eigen::Vector3d through_estimate = reg->T_fixed_moving * (truth_T_image_reference_.inverse() * p);
    per_target.push_back({{"label", label}, {"predicted_tre_mm", predicted ? (*predicted)[k] : 0.0}, {"true_tre_mm", (through_estimate - p).norm()}});
    ++k;
  };
  for (const auto& t : plan_.targets) add(t.label, t.p_lps_mm);
  for (const auto& t : plan_.trajectories) add(t.label, t.target_lps_mm);
  json residuals = json::array();
  for (std::size_t i = 0; i < reg->residuals_mm.size(); ++i) residuals.push_back({{"label", plan_.fiducials[i].label}, {"residual_mm", reg->residuals_mm[i]}});
  registration_ = {{"state", "done"},        {"fre_mm", reg->fre_mm},        {"fle_estimate_mm", reg->fle_estimate_mm},
                   {"residuals", residuals}, {"targets", per_target},        {"warnings", reg->warnings},
                   {"touches", dwells->size()}};
  phase_ = Phase::navigation;
}

json DemoScript::status() const {
  std::lock_guard lock(mutex_);
  const char* phase = phase_ == Phase::pivot ? "pivot" : phase_ == Phase::registration ? "registration" : phase_ == Phase::navigation ? "navigation" : "failed";
  json pivot = pivot_.is_null() ? json{{"state", phase_ == Phase::pivot ? "running" : "pending"}, {"poses", pivot_poses_.size()}} : pivot_;
  json reg = registration_.is_null()
                 ? json{{"state", phase_ == Phase::registration ? "running" : "pending"}, {"fiducials", plan_.fiducials.size()}}
                 : registration_;
  return {{"phase", phase}, {"pivot", pivot}, {"registration", reg}, {"pivot_s", timeline_.pivot_s}, {"registration_end_s", timeline_.registration_end_s}};
}

}  // namespace ignav::cli
