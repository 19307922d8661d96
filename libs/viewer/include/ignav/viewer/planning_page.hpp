// SPDX-License-Identifier: BSD-3-Clause
// The planner's side of the server, for `ignav plan` and the needle robot's page alike: the
// session, the CT as NIfTI, its isosurface, and the page's plan saved as Slicer markups.
//   GET  /api/session     {"mode", "ct", "plan_path", "plan"} and the caller's extra keys (TS Session)
//   GET  /api/volume.nii  the CT (halved in-plane beyond max_view_voxels)
//   GET  /api/isosurface  ?threshold=HU
//   POST /api/plan        the plan (TS Plan), checked, written; {"saved", "fiducials", "targets", "trajectories"}
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/streaming/web_server.hpp"

namespace ignav::viewer {

class PlanningPage {
 public:
  /// The volume must outlive the page. The plan file must end in .mrk.json; one that exists must
  /// be a plan (its error otherwise); a missing one is an empty plan, written on the first save.
  [[nodiscard]] static Result<std::unique_ptr<PlanningPage>> create(const Volume& volume, const std::string& name,
                                                                    const std::filesystem::path& plan_path, std::size_t max_view_voxels);
  ~PlanningPage();
  PlanningPage(const PlanningPage&) = delete;
  PlanningPage& operator=(const PlanningPage&) = delete;

  /// The routes above; the page must outlive them. `extra` joins the session's keys; on_saved sees
  /// each plan saved (from the server's thread).
  [[nodiscard]] std::vector<streaming::web::Route> routes(std::string mode, nlohmann::json extra = nlohmann::json::object(),
                                                          std::function<void(const Plan&)> on_saved = {});
  [[nodiscard]] const std::filesystem::path& plan_path() const;
  /// The plan as saved now (read under the lock that saves take).
  [[nodiscard]] Result<Plan> plan() const;

  struct Impl;

 private:
  explicit PlanningPage(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ignav::viewer
