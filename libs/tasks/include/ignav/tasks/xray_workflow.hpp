// SPDX-License-Identifier: BSD-3-Clause
// `ignav register xray --view`: the registration of tasks/xray.hpp run on its own thread, so that a
// page can follow it: the stage it is in (the patient, then the component), each CMA-ES run's best
// similarity and pose as it comes, the radiographs with the model's edges at the start and at the
// best pose so far, and the component's mesh where the best pose puts it in the CT.
// Thread-safe: the page's requests come from the server's thread, the registration runs on its own.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/mesh.hpp"
#include "ignav/core/result.hpp"
#include "ignav/tasks/xray.hpp"
#include "ignav/xray/registration.hpp"

namespace ignav::tasks {

enum class XrayPhase { loaded, patient, component, done, failed };
[[nodiscard]] std::string_view to_string(XrayPhase phase) noexcept;

struct XrayWorkflowState {
  XrayPhase phase = XrayPhase::loaded;
  std::optional<xray::SearchProgress> search;  ///< the current stage's last report
  /// Every report so far, in order, with the stage it came from (patient or component).
  std::vector<std::pair<XrayPhase, xray::SearchProgress>> history;
  int revision = 0;                            ///< counts the best poses' changes (the overlays' and the mesh's)
  Rigid3 T_carm_ct = Rigid3::Identity();       ///< the best so far (the start before the first report)
  std::optional<Rigid3> T_carm_component;      ///< the component's best so far (its given start before its search reports)
  double seconds = 0;                          ///< since start(), until done or failed
  std::string message;                         ///< why it failed
  nlohmann::json result;                       ///< register_xray's report, when done
};

class XrayWorkflow {
 public:
  /// Reads and checks the inputs (load_xray_inputs); nothing runs until start().
  [[nodiscard]] static Result<std::unique_ptr<XrayWorkflow>> create(const XrayRegistrationTaskOptions& options);
  ~XrayWorkflow();  ///< stops the registration at its next run and waits for it
  XrayWorkflow(const XrayWorkflow&) = delete;
  XrayWorkflow& operator=(const XrayWorkflow&) = delete;

  /// Starts the registration on its own thread; a second call does nothing.
  void start();
  /// Asks the registration to stop at its next CMA-ES run (it then fails as cancelled).
  void stop();
  /// Waits for the registration (started if it was not) and returns its report or its error.
  [[nodiscard]] Result<nlohmann::json> wait();

  [[nodiscard]] XrayWorkflowState state() const;
  [[nodiscard]] const XrayInputs& inputs() const;

  /// A view's radiograph (by index) with the model's edges (tasks::overlay_png) at the start or at
  /// the best pose so far (with the component once it has one); the last of each is kept until the
  /// revision changes. invalid_argument for a view that is not there.
  [[nodiscard]] Result<std::string> overlay(std::size_t view, bool at_start);
  /// The component's mesh in CT patient coordinates (LPS mm) at the best poses so far; not_found
  /// without a component, or before it has a pose (a located start comes with its search).
  [[nodiscard]] Result<Mesh> component_in_ct() const;

  struct Impl;

 private:
  explicit XrayWorkflow(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::tasks
