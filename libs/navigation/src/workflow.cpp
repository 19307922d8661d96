// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/workflow.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <tbb/task_arena.h>

#include "ignav/registration/coverage.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/paired_point.hpp"

namespace ignav::navigation {

std::string_view to_string(Step s) noexcept {
  switch (s) {
    case Step::none: return "none";
    case Step::pivot: return "pivot";
    case Step::registration: return "registration";
    case Step::surface: return "surface";
    case Step::accuracy: return "accuracy";
  }
  return "?";
}

std::string_view to_string(StepState s) noexcept {
  switch (s) {
    case StepState::pending: return "pending";
    case StepState::running: return "running";
    case StepState::computing: return "computing";
    case StepState::done: return "done";
    case StepState::refused: return "refused";
  }
  return "?";
}

struct Workflow::Impl {
  std::vector<PlanPoint> fiducials, targets;
  WorkflowOptions options;
  WorkflowCallbacks callbacks;
  mutable std::mutex mutex;
  std::optional<Eigen::Vector3d> tip;
  std::optional<Rigid3> T_image_reference;
  WorkflowStatus status;
  // pivot
  std::vector<Rigid3> pivot_poses;
  Clock::time_point pivot_start{};
  // registration and accuracy
  registration::HoldDetector trigger;
  std::optional<Eigen::Vector3d> accuracy_point;
  // surface
  SurfaceTarget surface;
  std::string surface_error;
  std::vector<Eigen::Vector3d> trace;
  std::atomic<double> search_progress{0.0};
  std::atomic<std::uint64_t> search_generation{0};  ///< a search whose number is not this one was cancelled
  std::uint64_t running_search = 0;                  ///< under the mutex: the search whose thread runs (0: none)
  std::jthread search;

  void learned_registration(const std::optional<Rigid3>& T, std::string by) {
    T_image_reference = T;
    status.registered = T.has_value();
    status.registered_by = T ? std::move(by) : std::string{};
    if (callbacks.on_registration) callbacks.on_registration(T);
  }

  void stop_active() {
    switch (status.active) {
      case Step::pivot: status.pivot.state = StepState::pending; break;
      case Step::registration:
        if (status.registration.state == StepState::running) status.registration.state = StepState::pending;
        break;
      case Step::surface:
        if (status.surface.state == StepState::computing) ++search_generation;
        status.surface.state = StepState::pending;
        break;
      case Step::accuracy: status.accuracy.state = StepState::pending; break;
      case Step::none: break;
    }
    status.active = Step::none;
  }

  Result<void> start(Step step) {
    if (status.surface.state == StepState::computing)
      return fail(Errc::invalid_argument, "Go-ICP is still searching for the surface registration; wait, or cancel it first");
    stop_active();
    status.active = step;
    trigger.reset();
    return {};
  }

  [[nodiscard]] std::size_t next_uncaptured(std::size_t from) const {
    const auto& f = status.registration.fiducials;
    for (std::size_t i = from; i < f.size(); ++i)
      if (!f[i].p_reference) return i;
    for (std::size_t i = 0; i < from && i < f.size(); ++i)
      if (!f[i].p_reference) return i;
    return f.size();
  }

  /// Paired-point registration on the touches so far (3 or more); `final`: adopt it.
  void update_registration(bool final) {
    auto& r = status.registration;
    std::vector<Eigen::Vector3d> fixed, moving;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < r.fiducials.size(); ++i)
      if (r.fiducials[i].p_reference) {
        fixed.push_back(fiducials[i].p_lps_mm);
        moving.push_back(*r.fiducials[i].p_reference);
        index.push_back(i);
      }
    if (fixed.size() < 3) {
      r.fre_mm.reset();
      return;
    }
    auto reg = registration::register_paired_points(fixed, moving);
    if (!reg) {
      r.fre_mm.reset();
      r.message = fmt::format("registration on {} touches failed: {}", fixed.size(), reg.error().message);
      if (final) r.state = StepState::refused;
      return;
    }
    r.fre_mm = reg->fre_mm;
    r.fle_estimate_mm = reg->fle_estimate_mm;
    r.warnings = reg->warnings;
    for (std::size_t k = 0; k < index.size(); ++k) r.fiducials[index[k]].residual_mm = reg->residuals_mm[k];
    r.targets.clear();
    std::vector<Eigen::Vector3d> target_points;
    for (const auto& t : targets) target_points.push_back(t.p_lps_mm);
    // With 3 touches the FRE says nothing about the FLE; the tracker's own noise is the floor.
    const double fle = std::max(reg->fle_estimate_mm, options.min_fle_mm);
    if (auto tre = registration::predict_tre_mm(fixed, target_points, fle))
      for (std::size_t k = 0; k < targets.size(); ++k) r.targets.push_back({targets[k].label, (*tre)[k]});
    if (final) {
      r.state = StepState::done;
      r.message = fmt::format("registered on {} of {} fiducials: FRE {:.2f} mm. A small FRE does not mean a small error at the target; "
                              "check the accuracy on a known point.",
                              fixed.size(), fiducials.size(), reg->fre_mm);
      learned_registration(reg->T_fixed_moving, "paired points");
      status.active = Step::none;
    }
  }
};

Workflow::Workflow(std::vector<PlanPoint> fiducials, std::vector<PlanPoint> targets, std::optional<Eigen::Vector3d> tip,
                   std::optional<Rigid3> T_image_reference, WorkflowOptions options, WorkflowCallbacks callbacks)
    : impl_(std::make_unique<Impl>()) {
  impl_->fiducials = std::move(fiducials);
  impl_->targets = std::move(targets);
  impl_->options = options;
  impl_->callbacks = std::move(callbacks);
  impl_->tip = tip;
  impl_->T_image_reference = T_image_reference;
  impl_->trigger = registration::HoldDetector(options.dwell);
  auto& s = impl_->status;
  s.tip_known = tip.has_value();
  s.registered = T_image_reference.has_value();
  if (s.registered) s.registered_by = "given";
  for (const auto& f : impl_->fiducials) s.registration.fiducials.push_back({f.label, std::nullopt, 0.0, 0.0});
  s.surface.min_coverage = options.min_coverage;
}

Workflow::~Workflow() {
  ++impl_->search_generation;
  if (impl_->search.joinable()) impl_->search.join();
}

void Workflow::set_surface(SurfaceTarget surface) {
  std::lock_guard lock(impl_->mutex);
  impl_->surface = std::move(surface);
  impl_->status.surface.model_available = impl_->surface.model && impl_->surface.field;
}

void Workflow::set_surface_error(std::string why) {
  std::lock_guard lock(impl_->mutex);
  impl_->surface_error = std::move(why);
  impl_->status.surface.message = impl_->surface_error;
}

void Workflow::observe(const std::optional<Rigid3>& T_reference_pointer, Clock::time_point t) {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  auto& s = I.status;
  switch (s.active) {
    case Step::none: return;
    case Step::pivot: {
      if (I.pivot_poses.empty() && T_reference_pointer) I.pivot_start = t;
      if (T_reference_pointer) I.pivot_poses.push_back(*T_reference_pointer);
      s.pivot.poses = I.pivot_poses.size();
      if (!I.pivot_poses.empty()) s.pivot.seconds = std::chrono::duration<double>(t - I.pivot_start).count();
      if (T_reference_pointer && I.pivot_poses.size() % 15 == 1) s.pivot.rotation_span_deg = calibration::rotation_span_deg(I.pivot_poses);
      return;
    }
    case Step::registration: {
      auto& r = s.registration;
      if (!I.tip || r.current >= r.fiducials.size()) return;
      if (!T_reference_pointer) return I.trigger.unseen(t);
      const auto capture = I.trigger.add(*T_reference_pointer * *I.tip, t);
      r.hold_progress = I.trigger.progress();
      if (!capture) return;
      // A touch must sit among those made already as its fiducial sits among theirs (a rigid
      // transform keeps distances): one that does not was on another point.
      double worst = 0;
      for (std::size_t j = 0; j < r.fiducials.size(); ++j)
        if (j != r.current && r.fiducials[j].p_reference)
          worst = std::max(worst, std::abs((capture->mean - *r.fiducials[j].p_reference).norm() -
                                           (I.fiducials[r.current].p_lps_mm - I.fiducials[j].p_lps_mm).norm()));
      if (worst > I.options.max_touch_mismatch_mm) {
        r.message = fmt::format("that touch was not on {}: its distances to the fiducials touched already are {:.1f} mm off the plan's; "
                                "touch {} again, or skip it",
                                r.fiducials[r.current].label, worst, r.fiducials[r.current].label);
        ++r.rejected_touches;
        return;
      }
      r.fiducials[r.current].p_reference = capture->mean;
      r.fiducials[r.current].rms_spread_mm = capture->rms_spread_mm;
      r.current = I.next_uncaptured(r.current + 1);
      I.update_registration(r.current >= r.fiducials.size());
      if (r.current < r.fiducials.size()) r.message = fmt::format("touch {} and hold still", r.fiducials[r.current].label);
      return;
    }
    case Step::surface: {
      if (!T_reference_pointer || !I.tip || s.surface.state != StepState::running) return;
      const Eigen::Vector3d p = *T_reference_pointer * *I.tip;
      if (!I.trace.empty() && (p - I.trace.back()).norm() < 0.5) return;  // a resting tip adds nothing
      I.trace.push_back(p);
      s.surface.samples = I.trace.size();
      return;
    }
    case Step::accuracy: {
      auto& a = s.accuracy;
      if (!I.tip || !I.T_image_reference || !I.accuracy_point) return;
      if (!T_reference_pointer) return I.trigger.unseen(t);
      const Eigen::Vector3d p_image = *I.T_image_reference * (*T_reference_pointer * *I.tip);
      // Only a hold near the point counts: a tip resting elsewhere when the check starts is not a touch.
      if ((p_image - *I.accuracy_point).norm() > I.options.accuracy_capture_mm) {
        I.trigger.reset();
        a.hold_progress = 0;
        return;
      }
      const auto capture = I.trigger.add(p_image, t);
      a.hold_progress = I.trigger.progress();
      if (!capture) return;
      const Eigen::Vector3d e = capture->mean - *I.accuracy_point;
      a.checks.push_back({a.label, e, e.norm()});
      a.state = StepState::done;
      a.message = fmt::format("{}: {:.2f} mm off ({:+.2f}, {:+.2f}, {:+.2f} mm LPS)", a.label, e.norm(), e.x(), e.y(), e.z());
      s.active = Step::none;
      return;
    }
  }
}

Result<void> Workflow::start_pivot() {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  if (auto ok = I.start(Step::pivot); !ok) return ok;
  I.pivot_poses.clear();
  I.status.pivot = PivotStatus{};
  I.status.pivot.state = StepState::running;
  I.status.pivot.message = fmt::format("put the tip in a divot and pivot the pointer, at least {:g} degrees each way", I.options.pivot.min_rotation_span_deg);
  return {};
}

Result<void> Workflow::finish_pivot() {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  auto& p = I.status.pivot;
  if (I.status.active != Step::pivot) return fail(Errc::invalid_argument, "no pivot collection is running: start it first");
  I.status.active = Step::none;
  auto result = calibration::calibrate_pivot(I.pivot_poses, I.options.pivot);
  if (!result) {
    p.state = StepState::refused;
    p.message = fmt::format("refused: {}", result.error().message);
    return {};
  }
  p.result = *result;
  p.rotation_span_deg = result->rotation_span_deg;
  if (result->rms_mm > I.options.max_pivot_rms_mm) {
    p.state = StepState::refused;
    p.message = fmt::format("refused: the RMS is {:.2f} mm, more than {:.2f} mm; the tip slipped in the divot, or the tool's markers are poorly seen",
                            result->rms_mm, I.options.max_pivot_rms_mm);
    return {};
  }
  p.state = StepState::done;
  p.message = fmt::format("tip at ({:.2f}, {:.2f}, {:.2f}) mm in the pointer's frame, RMS {:.2f} mm over {} poses, {:.0f} degrees",
                          result->p_tool_tip.x(), result->p_tool_tip.y(), result->p_tool_tip.z(), result->rms_mm, result->poses_used,
                          result->rotation_span_deg);
  I.tip = result->p_tool_tip;
  I.status.tip_known = true;
  if (I.callbacks.on_tip) I.callbacks.on_tip(*I.tip);
  // A registration made with the old tip is not to be trusted with the new one.
  if (I.T_image_reference && I.status.registered_by != "given") {
    I.learned_registration(std::nullopt, "");
    p.message += "; the registration made with the old tip was dropped: register again";
  }
  return {};
}

Result<void> Workflow::start_registration(const std::string& from_label) {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  auto& r = I.status.registration;
  if (!I.tip) return fail(Errc::invalid_argument, "the pointer's tip is not known: pivot-calibrate it first (or start with --tip)");
  if (I.fiducials.size() < 3)
    return fail(Errc::invalid_argument, fmt::format("the plan has {} fiducials; paired-point registration needs 3 or more", I.fiducials.size()));
  std::size_t from = 0;
  if (!from_label.empty()) {
    const auto it = std::find_if(I.fiducials.begin(), I.fiducials.end(), [&](const PlanPoint& f) { return f.label == from_label; });
    if (it == I.fiducials.end()) return fail(Errc::not_found, fmt::format("no fiducial '{}' in the plan", from_label));
    from = static_cast<std::size_t>(it - I.fiducials.begin());
  }
  if (auto ok = I.start(Step::registration); !ok) return ok;
  if (from_label.empty())
    for (auto& f : r.fiducials) f = {f.label, std::nullopt, 0.0, 0.0};
  else
    r.fiducials[from].p_reference.reset();
  r.current = from;
  r.state = StepState::running;
  r.hold_progress = 0;
  r.message = fmt::format("touch {} and hold still", r.fiducials[from].label);
  I.update_registration(false);
  return {};
}

Result<void> Workflow::skip_fiducial() {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  auto& r = I.status.registration;
  if (I.status.active != Step::registration) return fail(Errc::invalid_argument, "no registration is running");
  const std::size_t next = I.next_uncaptured(r.current + 1);
  if (next == r.current || next >= r.fiducials.size()) return fail(Errc::invalid_argument, fmt::format("{} is the last fiducial left to touch", r.fiducials[r.current].label));
  r.current = next;
  I.trigger.reset();
  r.message = fmt::format("touch {} and hold still", r.fiducials[r.current].label);
  return {};
}

Result<void> Workflow::accept_registration() {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  auto& r = I.status.registration;
  if (I.status.active != Step::registration) return fail(Errc::invalid_argument, "no registration is running");
  const auto touched = std::count_if(r.fiducials.begin(), r.fiducials.end(), [](const FiducialCapture& f) { return f.p_reference.has_value(); });
  if (touched < 3) return fail(Errc::invalid_argument, fmt::format("{} fiducials touched; registration needs 3 or more", touched));
  I.update_registration(true);
  return {};
}

Result<void> Workflow::start_trace() {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  if (!I.tip) return fail(Errc::invalid_argument, "the pointer's tip is not known: pivot-calibrate it first (or start with --tip)");
  if (!I.surface.model || !I.surface.field)
    return fail(Errc::not_found, I.surface_error.empty() ? "the CT's surface is not ready yet (it is built from the CT when the session starts)"
                                                         : fmt::format("there is no surface to register to: {}", I.surface_error));
  if (auto ok = I.start(Step::surface); !ok) return ok;
  I.trace.clear();
  I.status.surface = SurfaceStatus{};
  I.status.surface.model_available = true;
  I.status.surface.min_coverage = I.options.min_coverage;
  I.status.surface.state = StepState::running;
  I.status.surface.message = "slide the tip over the surface, covering as much of it as you can reach";
  return {};
}

Result<void> Workflow::finish_trace() {
  auto& I = *impl_;
  std::jthread previous;  // a finished or cancelled search, joined after the lock is released
  std::lock_guard lock(I.mutex);
  auto& s = I.status.surface;
  if (I.status.active != Step::surface || s.state != StepState::running) return fail(Errc::invalid_argument, "no tracing is running: start it first");
  auto thinned = registration::downsample(I.trace, I.options.trace_spacing_mm);
  const auto refuse = [&](std::string why) {
    s.state = StepState::refused;
    s.message = std::move(why);
    I.status.active = Step::none;
    return Result<void>{};
  };
  if (!thinned) return refuse(fmt::format("refused: {}", thinned.error().message));
  s.points = thinned->size();
  if (thinned->size() < I.options.min_trace_points)
    return refuse(fmt::format("refused: {} points {:g} mm apart were traced; trace more of the surface (at least {})", thinned->size(),
                              I.options.trace_spacing_mm, I.options.min_trace_points));
  auto coverage = registration::tracing_coverage(*thinned, I.surface.model->surface_area_mm2());
  if (!coverage) return refuse(fmt::format("refused: the coverage could not be measured: {}", coverage.error().message));
  s.coverage = coverage->fraction;
  if (coverage->fraction < I.options.min_coverage)
    return refuse(fmt::format("refused: the tracing covers {:.0f} % of the surface, less than the {:.0f} % a reliable registration needs; trace more of it",
                              100 * coverage->fraction, 100 * I.options.min_coverage));
  s.state = StepState::computing;
  s.message = fmt::format("{} points cover {:.0f} % of the surface; Go-ICP is searching every rotation", thinned->size(), 100 * coverage->fraction);
  I.search_progress = 0.0;
  const std::uint64_t id = ++I.search_generation;
  previous = std::move(I.search);
  I.running_search = id;
  I.search = std::jthread([this, id, points = std::move(*thinned), surface = I.surface] {
    auto& J = *impl_;
    registration::GoIcpOptions o = J.options.go_icp;
    o.progress = [&J, id, caller = std::move(o.progress)](double f) {
      J.search_progress = f;
      if (caller && !caller(f)) return false;
      return J.search_generation == id;
    };
    // Go-ICP bounds in parallel; it leaves one core to tracking, recording and the page.
    tbb::task_arena arena(std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1));
    Result<registration::GoIcpResult> result = fail(Errc::invalid_argument, "Go-ICP did not run");
    arena.execute([&] { result = registration::go_icp(*surface.model, *surface.field, points, o); });
    std::lock_guard done(J.mutex);
    if (J.running_search == id) J.running_search = 0;  // cancelled or not; a newer search's stays
    auto& st = J.status.surface;
    if (J.search_generation != id || st.state != StepState::computing) return;  // cancelled: the status says so already
    J.status.active = Step::none;
    if (!result) {
      st.state = StepState::refused;
      st.message = fmt::format("Go-ICP failed: {}", result.error().message);
      return;
    }
    st.result = *result;
    st.search_progress = 1.0;
    st.state = StepState::done;
    std::string found = "best found (time limit)";
    if (result->optimal) {
      found = result->unresolved_cubes == 0
                  ? "globally optimal"
                  : fmt::format("globally optimal (every other pose that fits nearly as well lies within {:.1f} mm of it)", result->unresolved_within_mm);
    }
    st.message = fmt::format("registered on the surface: RMS {:.2f} mm, {:.0f} % inliers, {} in {:.1f} s. Check the accuracy on a known point.",
                             result->rms_mm, 100 * result->inlier_fraction, found, result->seconds);
    J.learned_registration(result->T_model_points, "surface");
  });
  return {};
}

Result<void> Workflow::start_accuracy(const std::string& label) {
  auto& I = *impl_;
  std::lock_guard lock(I.mutex);
  if (!I.tip || !I.T_image_reference) return fail(Errc::invalid_argument, "calibrate the pointer and register first: the check measures their error");
  const PlanPoint* point = nullptr;
  for (const auto* list : {&I.targets, &I.fiducials})
    for (const auto& p : *list)
      if (p.label == label && !point) point = &p;
  if (!point) return fail(Errc::not_found, fmt::format("no fiducial or target '{}' in the plan", label));
  if (auto ok = I.start(Step::accuracy); !ok) return ok;
  I.accuracy_point = point->p_lps_mm;
  auto& a = I.status.accuracy;
  a.state = StepState::running;
  a.label = label;
  a.hold_progress = 0;
  a.message = fmt::format("touch {} and hold still (a hold within {:g} mm of it counts)", label, I.options.accuracy_capture_mm);
  return {};
}

void Workflow::cancel() {
  std::lock_guard lock(impl_->mutex);
  impl_->stop_active();
}

WorkflowStatus Workflow::status() const {
  std::lock_guard lock(impl_->mutex);
  WorkflowStatus s = impl_->status;
  s.p_pointer_tip = impl_->tip;
  s.T_image_reference = impl_->T_image_reference;
  if (s.surface.state == StepState::computing) s.surface.search_progress = impl_->search_progress;
  s.surface.search_running = impl_->running_search != 0;
  return s;
}

}  // namespace ignav::navigation
