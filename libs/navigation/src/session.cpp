// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/session.hpp"

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

#include "ignav/imaging/isosurface.hpp"

namespace ignav::navigation {

/// The pointer's setup as the session learns it (calibration, then registration). Shared with the
/// workflow's callbacks, which may run on the tracking thread or on the surface search's.
struct Session::Learned {
  mutable std::mutex mutex;
  PointerSetup setup;
  bool tip_known = false;
  bool registered = false;

  struct Snapshot {
    PointerSetup setup;
    bool tip_known;
    bool registered;
    [[nodiscard]] bool ready() const { return tip_known && registered; }
  };
  [[nodiscard]] Snapshot get() const {
    std::lock_guard lock(mutex);
    return {setup, tip_known, registered};
  }
};

namespace {

Rigid3 translation(const Eigen::Vector3d& p) {
  Rigid3 T = Rigid3::Identity();
  T.translation() = p;
  return T;
}

ToolStatus known(bool yes) { return yes ? ToolStatus::ok : ToolStatus::invalid; }

/// The frames to stream (FrameOutput::stream).
std::vector<TrackingFrame> stream_frames(const TrackingFrame& frame, const PointerView& view, const PointerSetup& setup, bool tip_known, bool ready) {
  const bool seen = view.visibility == Visibility::ok;  // judged at the frame's own time: never stale here
  const ToolStatus status = seen ? ToolStatus::ok : ToolStatus::missing;
  const FrameId reference = setup.reference.name.empty() ? frame.tracker : setup.reference;
  const Rigid3 tip = translation(setup.p_pointer_tip);
  std::vector<TrackingFrame> out;
  TrackingFrame relative{frame.stamp, reference, {{setup.pointer, view.T_reference_pointer, status, 0}}};
  if (tip_known) relative.tools.push_back({tip_frame(setup.pointer), view.T_reference_pointer * tip, status, 0});
  out.push_back(std::move(relative));
  if (ready) out.push_back({frame.stamp, FrameId{"Ras"}, {{tip_frame(setup.pointer), T_ras_lps() * view.T_image_pointer * tip, status, 0}}});
  TrackingFrame tracker{frame.stamp, frame.tracker, {}};
  for (const auto& t : frame.tools)
    if (t.tool == setup.reference) tracker.tools.push_back(t);
  if (!tracker.tools.empty()) out.push_back(std::move(tracker));
  return out;
}

}  // namespace

Session::Session(Plan plan, SessionOptions options) : plan_(std::move(plan)), learned_(std::make_shared<Learned>()), keyboard_(std::move(options.keyboard)) {
  learned_->setup = options.pointer;
  learned_->tip_known = options.tip_known;
  learned_->registered = options.registered;
  WorkflowCallbacks callbacks;
  callbacks.on_tip = [learned = learned_](const Eigen::Vector3d& p) {
    std::lock_guard lock(learned->mutex);
    learned->setup.p_pointer_tip = p;
    learned->tip_known = true;
  };
  callbacks.on_registration = [learned = learned_](const std::optional<Rigid3>& T) {
    std::lock_guard lock(learned->mutex);
    learned->setup.T_image_reference = T.value_or(Rigid3::Identity());
    learned->registered = T.has_value();
  };
  workflow_ = std::make_shared<Workflow>(plan_.fiducials, target_points(plan_),
                                         options.tip_known ? std::optional(options.pointer.p_pointer_tip) : std::nullopt,
                                         options.registered ? std::optional(options.pointer.T_image_reference) : std::nullopt,
                                         options.workflow, std::move(callbacks));
}

Session::~Session() = default;

PointerSetup Session::setup() const { return learned_->get().setup; }
bool Session::tip_known() const { return learned_->get().tip_known; }
bool Session::registered() const { return learned_->get().registered; }

void Session::set_script(std::shared_ptr<SessionScript> script) {
  std::lock_guard lock(mutex_);
  script_ = std::move(script);
}

void Session::begin_script() {
  std::shared_ptr<SessionScript> script;
  {
    std::lock_guard lock(mutex_);
    script = script_;
  }
  if (script) script->begin();
}

FrameOutput Session::on_frame(const TrackingFrame& frame) {
  std::shared_ptr<SessionScript> script;
  double t_s = 0.0;
  {
    std::lock_guard lock(mutex_);
    if (!first_stamp_) first_stamp_ = frame.stamp;
    t_s = std::chrono::duration<double>(frame.stamp - *first_stamp_).count();
    script = script_;
  }
  // The script acts before the workflows take the frame in: a step it ends at this frame's time
  // (the pivot) must not take in the frame itself, which a loaded machine's late camera may
  // deliver from well into the next part of the motion.
  if (script) script->before_frame(t_s);

  FrameOutput out;
  out.t_s = t_s;
  const auto before = learned_->get();
  out.view = locate_pointer(frame, frame.stamp, before.setup);
  workflow_->observe(out.view.visibility == Visibility::ok ? std::optional(out.view.T_reference_pointer) : std::nullopt, frame.stamp);

  if (keyboard_) {
    const ToolPose* panel = find_tool(frame, keyboard_->panel);
    const ToolPose* pointer = find_tool(frame, before.setup.pointer);
    std::optional<Eigen::Vector3d> p;
    if (panel && pointer && panel->status == ToolStatus::ok && pointer->status == ToolStatus::ok && before.tip_known)
      p = tip_in_panel(panel->T_tracker_tool, pointer->T_tracker_tool, before.setup.p_pointer_tip);
    const auto fired = keyboard_->keys.observe(p, frame.stamp);
    std::optional<KeyPress> press;
    if (fired) {
      const auto& key = keyboard_->keys.hotspots()[*fired];
      press = KeyPress{key.name, key.action, 0, "ok"};
      if (!key.action.starts_with("view.")) {  // the page's own actions are the page's to do
        if (auto ok = command(key.action); !ok) press->result = ok.error().message;
      }
    }
    const auto k = keyboard_->keys.state();
    std::lock_guard lock(mutex_);
    keyboard_status_.touching = k.touching ? std::optional(keyboard_->keys.hotspots()[*k.touching].name) : std::nullopt;
    keyboard_status_.progress = k.progress;
    if (press) {
      press->seq = ++presses_;
      keyboard_status_.last = std::move(*press);
    }
  }

  // The workflows may have learned the tip or the registration from this very frame.
  const auto s = learned_->get();
  if (out.view.visibility == Visibility::ok) place_in_image(out.view, s.setup);
  out.record.push_back(frame);
  out.record.push_back({frame.stamp, s.setup.pointer, {{tip_frame(s.setup.pointer), translation(s.setup.p_pointer_tip), known(s.tip_known), 0}}});
  const FrameId reference = s.setup.reference.name.empty() ? frame.tracker : s.setup.reference;
  out.record.push_back({frame.stamp, FrameId{"Image"}, {{reference, s.setup.T_image_reference, known(s.registered), 0}}});
  out.stream = stream_frames(frame, out.view, s.setup, s.tip_known, s.ready());
  std::lock_guard lock(mutex_);
  latest_ = frame;
  return out;
}

ViewState Session::state(Clock::time_point now) {
  ViewState v;
  std::shared_ptr<SessionScript> script;
  std::optional<TrackingFrame> latest;
  {
    std::lock_guard lock(mutex_);
    v.seq = ++seq_;
    latest = latest_;
    if (keyboard_) v.keyboard = keyboard_status_;
    script = script_;
  }
  const auto s = learned_->get();
  const PointerView view = locate_pointer(latest, now, s.setup);
  v.visibility = view.visibility == Visibility::ok && !s.ready() ? Visibility::unregistered : view.visibility;
  v.age = view.age;
  if (latest) {
    const auto wall = std::chrono::system_clock::now() - std::chrono::duration_cast<std::chrono::system_clock::duration>(now - latest->stamp);
    v.frame_wall_ms = std::chrono::duration<double, std::milli>(wall.time_since_epoch()).count();
    for (const auto& t : latest->tools)
      v.tools.push_back({t.tool.name, t.status, t.status == ToolStatus::ok ? std::optional<Eigen::Vector3d>(t.T_tracker_tool.translation()) : std::nullopt});
    v.tools_frame = latest->tracker.name;
  }
  if (v.visibility == Visibility::ok) {
    v.tip_lps_mm = view.tip_image;
    v.pointing_lps = view.pointing_image;
    for (const auto& t : plan_.targets) v.targets.push_back({t.label, guide_to_point(view.tip_image, t.p_lps_mm)});
    for (const auto& t : plan_.trajectories)
      v.trajectories.push_back({t.label, guide_along(view.tip_image, view.pointing_image, t.entry_lps_mm, t.target_lps_mm)});
  }
  v.workflow = workflow_->status();
  if (script) v.script = script->status();
  return v;
}

Result<void> Session::command(std::string_view action, const std::string& label) {
  Workflow& w = *workflow_;
  if (action == "pivot.start") return w.start_pivot();
  if (action == "pivot.finish") return w.finish_pivot();
  if (action == "registration.start") return w.start_registration(label);
  if (action == "registration.skip") return w.skip_fiducial();
  if (action == "registration.accept") return w.accept_registration();
  if (action == "surface.start") return w.start_trace();
  if (action == "surface.finish") return w.finish_trace();
  if (action == "accuracy.start") return w.start_accuracy(label);
  if (action == "cancel") {
    w.cancel();
    return {};
  }
  return fail(Errc::invalid_argument, fmt::format("unknown workflow action '{}': pivot.start, pivot.finish, registration.start, registration.skip, "
                                                  "registration.accept, surface.start, surface.finish, accuracy.start or cancel",
                                                  action));
}

Result<SurfaceTarget> build_surface_target(const Volume& ct, double threshold_hu) {
  auto iso = imaging::isosurface(ct, {.threshold = threshold_hu, .max_voxels = 2'000'000});
  if (!iso) return fail(iso.error(), fmt::format("the CT's isosurface at {:g} HU: ", threshold_hu));
  auto model = registration::SurfaceModel::from_mesh(iso->mesh, 1.0);
  if (!model) return fail(model.error(), fmt::format("the CT's isosurface at {:g} HU: ", threshold_hu));
  auto field = registration::DistanceField::build(*model);
  if (!field) return fail(field.error(), "the distance field of the CT's surface: ");
  return SurfaceTarget{std::make_shared<registration::SurfaceModel>(std::move(*model)),
                       std::make_shared<registration::DistanceField>(std::move(*field))};
}

}  // namespace ignav::navigation
