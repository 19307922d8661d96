// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/xray_workflow.hpp"

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include <fmt/format.h>

namespace ignav::tasks {

std::string_view to_string(XrayPhase phase) noexcept {
  switch (phase) {
    case XrayPhase::loaded: return "loaded";
    case XrayPhase::patient: return "patient";
    case XrayPhase::component: return "component";
    case XrayPhase::done: return "done";
    case XrayPhase::failed: return "failed";
  }
  return "unknown";
}

struct XrayWorkflow::Impl {
  XrayRegistrationTaskOptions options;
  XrayInputs inputs;
  mutable std::mutex mutex;
  XrayWorkflowState state;
  std::chrono::steady_clock::time_point started;
  std::atomic<bool> stop{false};
  std::thread worker;
  bool running = false;
  Result<nlohmann::json> outcome = fail(Errc::cancelled, "the registration has not run");
  /// The overlays kept: per (view, at_start), the revision they were drawn at and the PNG.
  std::map<std::pair<std::size_t, bool>, std::pair<int, std::string>> overlays;

  void report(XrayPhase phase, const xray::SearchProgress& p) {
    std::lock_guard lock(mutex);
    state.phase = phase;
    state.search = p;
    state.history.emplace_back(phase, p);
    ++state.revision;
    if (phase == XrayPhase::patient)
      state.T_carm_ct = p.pose;
    else
      state.T_carm_component = p.pose;
    state.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }

  void run() {
    XrayRegistrationTaskOptions o = options;
    o.registration.progress = [this, user = options.registration.progress](const xray::SearchProgress& p) {
      report(XrayPhase::patient, p);
      if (user) user(p);
    };
    o.component_registration.progress = [this, user = options.component_registration.progress](const xray::SearchProgress& p) {
      report(XrayPhase::component, p);
      if (user) user(p);
    };
    o.registration.stop = o.component_registration.stop = [this] { return stop.load(); };
    auto r = register_xray(inputs, o);
    std::lock_guard lock(mutex);
    state.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (r) {
      state.phase = XrayPhase::done;
      state.result = *r;  // its poses are the last runs' reports' (xray/registration.hpp)
    } else {
      state.phase = XrayPhase::failed;
      state.message = r.error().message;
    }
    outcome = std::move(r);
  }
};

XrayWorkflow::XrayWorkflow(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

XrayWorkflow::~XrayWorkflow() {
  impl_->stop = true;
  if (impl_->worker.joinable()) impl_->worker.join();
}

Result<std::unique_ptr<XrayWorkflow>> XrayWorkflow::create(const XrayRegistrationTaskOptions& options) {
  auto inputs = load_xray_inputs(options);
  if (!inputs) return std::unexpected(inputs.error());
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->inputs = std::move(*inputs);
  impl->state.T_carm_ct = impl->inputs.T_start;
  impl->state.T_carm_component = impl->inputs.T_component_start;
  return std::unique_ptr<XrayWorkflow>(new XrayWorkflow(std::move(impl)));
}

void XrayWorkflow::start() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->running) return;
  impl_->running = true;
  impl_->started = std::chrono::steady_clock::now();
  impl_->state.phase = XrayPhase::patient;
  impl_->worker = std::thread([this] { impl_->run(); });
}

void XrayWorkflow::stop() { impl_->stop = true; }

Result<nlohmann::json> XrayWorkflow::wait() {
  start();
  if (impl_->worker.joinable()) impl_->worker.join();
  std::lock_guard lock(impl_->mutex);
  return impl_->outcome;
}

XrayWorkflowState XrayWorkflow::state() const {
  std::lock_guard lock(impl_->mutex);
  XrayWorkflowState s = impl_->state;
  if (s.phase == XrayPhase::patient || s.phase == XrayPhase::component)
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - impl_->started).count();
  return s;
}

const XrayInputs& XrayWorkflow::inputs() const { return impl_->inputs; }

Result<std::string> XrayWorkflow::overlay(std::size_t view, bool at_start) {
  Rigid3 T = impl_->inputs.T_start;
  std::optional<Rigid3> T_component;
  int revision = 0;
  {
    std::lock_guard lock(impl_->mutex);
    if (!at_start) {
      T = impl_->state.T_carm_ct;
      T_component = impl_->state.T_carm_component;
      revision = impl_->state.revision;
    }
    const auto kept = impl_->overlays.find({view, at_start});
    if (kept != impl_->overlays.end() && kept->second.first == revision) return kept->second.second;
  }
  // Drawn outside the lock: the registration's reports must not wait for a DRR.
  auto model = overlay_model(impl_->inputs, view, T, T_component);
  if (!model) return std::unexpected(model.error());
  auto png = overlay_png(impl_->inputs.views[view].image, *model);
  if (!png) return std::unexpected(png.error());
  std::lock_guard lock(impl_->mutex);
  impl_->overlays[{view, at_start}] = {revision, *png};
  return *png;
}

Result<Mesh> XrayWorkflow::component_in_ct() const {
  if (!impl_->inputs.component) return fail(Errc::not_found, "this registration has no component (give --component)");
  Rigid3 T_carm_ct, T_carm_component;
  {
    std::lock_guard lock(impl_->mutex);
    if (!impl_->state.T_carm_component) return fail(Errc::not_found, "the component has no pose yet: its search starts after the patient's");
    T_carm_ct = impl_->state.T_carm_ct;
    T_carm_component = *impl_->state.T_carm_component;
  }
  const Rigid3 T_ct_component = T_carm_ct.inverse() * T_carm_component;
  Mesh out;
  out.triangles = impl_->inputs.component->mesh.triangles;
  out.points.reserve(impl_->inputs.component->mesh.points.size());
  for (const auto& p : impl_->inputs.component->mesh.points) out.points.push_back(T_ct_component * p);
  return out;
}

}  // namespace ignav::tasks
