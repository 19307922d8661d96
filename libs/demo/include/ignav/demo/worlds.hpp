// SPDX-License-Identifier: BSD-3-Clause
// The simulated worlds that `ignav navigate` runs in (and `make demo` shows): a CT placed in front
// of a simulated tracker, a reference clamped beside it, a pointer moving over the plan and, with
// a keyboard tool, a virtual keyboard lying beside the phantom.
//  - optical_world: a Polaris-like optical tracker (its working volume, FLE, dropouts).
//  - webcam_world: a simulated webcam that is first calibrated from rendered checkerboard views
//    (the detection and Zhang calibration of `ignav calibrate camera`), then tracks printed-marker
//    tools with the calibrated intrinsics, not the simulation's.
// Each gives the tracker, what the session may know from the start, and the truth; scripted, the
// pointer goes through the demo's session (demo_script.hpp) and nothing is known at the start.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/demo/demo_script.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/navigation/guidance.hpp"
#include "ignav/navigation/workflow.hpp"
#include "ignav/sim/motions.hpp"
#include "ignav/sim/scene.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/tracker.hpp"

namespace ignav::demo {

struct WorldOptions {
  std::string pointer = "Stylus";
  std::string reference = "Reference";
  std::optional<io::ToolDefinition> keyboard;  ///< a panel with hot spots, put beside the phantom
  bool scripted = false;                       ///< the demo's session (demo_script.hpp)
  double rate_hz = 120.0;                      ///< optical: the tracker's frame rate
  double dropout_probability = 0.0;            ///< optical: per tool and frame
};

struct World {
  std::unique_ptr<tracking::Tracker> tracker;
  tracking::CameraTracker* camera = nullptr;  ///< the same tracker when it is a camera's (the page's tracker view)
  std::optional<sim::WorkingVolume> working_volume;  ///< where an optical tracker sees (the page draws it)
  /// The pointer's setup; tip and registration are the truth unless scripted (then unknown).
  navigation::PointerSetup setup;
  bool tip_known = false;
  bool registered = false;
  navigation::WorkflowOptions workflow;  ///< acceptance sized for this tracker's noise
  std::string description;
  std::string registration_source;
  std::shared_ptr<sim::TouchableMotion> pointer_motion;  ///< the page can send the tip to a hot spot
  Rigid3 T_tracker_keyboard = Rigid3::Identity();
  std::optional<ScriptSetup> script;  ///< scripted: what the DemoScript needs
};

[[nodiscard]] Result<World> optical_world(const Volume& ct, const Plan& plan, const WorldOptions& options);
/// tools: the printed pointer and reference (data/demo/webcam_tools.json).
[[nodiscard]] Result<World> webcam_world(const Volume& ct, const Plan& plan, const std::filesystem::path& tools, const WorldOptions& options);

/// The page's commands to the simulated world: cover the pointer's markers, stall the tracker, or
/// rest the tip on one of the keyboard's hot spots. Thread-safe (the page's thread commands, the
/// tracking thread asks).
class WorldControls {
 public:
  WorldControls(const World& world, std::optional<io::ToolDefinition> keyboard);
  void occlude(std::chrono::duration<double> d);
  void freeze(std::chrono::duration<double> d);
  /// not_found for a hot spot the keyboard lacks; invalid_argument when there is no keyboard.
  Result<void> touch(const std::string& hotspot, std::chrono::duration<double> d);
  [[nodiscard]] bool frozen() const;
  /// Marks the pointer missing while it is covered.
  void apply(TrackingFrame& frame) const;

 private:
  FrameId pointer_;
  std::shared_ptr<sim::TouchableMotion> pointer_motion_;
  Rigid3 T_tracker_keyboard_;
  std::optional<io::ToolDefinition> keyboard_;
  std::atomic<std::int64_t> occluded_until_ns_{0};
  std::atomic<std::int64_t> frozen_until_ns_{0};
};

}  // namespace ignav::demo
