// SPDX-License-Identifier: BSD-3-Clause
// A navigation session: the pointer, the reference, the plan, the guided workflows and the
// virtual keyboard, fed one tracking frame at a time. The caller owns the threads, the tracker and
// the sockets; the session owns every rule about what a frame means:
//  - on_frame (the tracking thread): the pointer against the reference, located once per frame;
//    the workflows and the keyboard take it in; out come the frames to record and to stream.
//  - state (the view loop, with its own clock): what the page may show now. A pose is shown only
//    when it is seen, fresh, and the tip is calibrated and the image registered (`unregistered`
//    otherwise), with guidance to every target and trajectory of the plan.
//  - command (the page or a keyboard key): a workflow action.
// A scripted session (the demo) hooks in as a SessionScript: it sees each frame's time before the
// workflows do, and its status goes out with the state.
//
// Thread-safe: the three entry points may be called from different threads.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/tracking_frame.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/navigation/guidance.hpp"
#include "ignav/navigation/keyboard.hpp"
#include "ignav/navigation/workflow.hpp"

namespace ignav::navigation {

/// A tracked panel of hot spots (keyboard.hpp) and the tool that carries it.
struct KeyboardSetup {
  FrameId panel;
  VirtualKeyboard keys;
};

struct SessionOptions {
  PointerSetup pointer;     ///< its tip and registration count only where the flags below say they are known
  bool tip_known = false;   ///< from a file, a recording or the simulation
  bool registered = false;  ///< likewise
  WorkflowOptions workflow;
  std::optional<KeyboardSetup> keyboard;
};

struct KeyPress {
  std::string name;
  std::string action;
  std::uint64_t seq = 0;  ///< counts the presses, so the page sees each once
  std::string result;     ///< "ok", or why the action was refused
};

struct KeyboardStatus {
  std::optional<std::string> touching;  ///< the hot spot under the tip
  double progress = 0.0;
  std::optional<KeyPress> last;
};

/// A scripted session's account: its phase, and the simulation's truth beside what was measured.
struct ScriptStatus {
  std::string phase;    ///< waiting, pivot, registration, navigation or failed
  std::string failure;  ///< why it failed (empty otherwise)
  double pivot_s = 0.0;             ///< when the pivoting ends, from the script's start
  double registration_end_s = 0.0;  ///< when the touches end
  std::optional<double> true_tip_error_mm;
  struct TargetTruth {
    std::string label;
    double true_tre_mm = 0.0;
  };
  std::optional<std::vector<TargetTruth>> true_target_errors;  ///< once registered
  /// A camera calibrated by the script first (the webcam demo).
  struct CameraCheck {
    std::size_t views = 0;
    std::size_t views_rendered = 0;
    std::string board;
    double rms_px = 0.0;
    double fx_px = 0.0;
    double fx_error_percent = 0.0;
    double cx_error_px = 0.0;
    double cy_error_px = 0.0;
    double seconds = 0.0;
  };
  std::optional<CameraCheck> camera;
};

/// A script that drives the workflows as a user would (the demo's).
class SessionScript {
 public:
  virtual ~SessionScript() = default;
  /// Starts the script (a page came, or nobody did for long enough); idempotent.
  virtual void begin() = 0;
  /// With each frame's session time (seconds since the first frame), before the workflows take it in.
  virtual void before_frame(double t_s) = 0;
  [[nodiscard]] virtual ScriptStatus status() const = 0;
};

struct TrackedTool {
  std::string name;
  ToolStatus status = ToolStatus::ok;
  std::optional<Eigen::Vector3d> p_mm;  ///< where it is (in ViewState::tools_frame) when tracked
};

struct TargetGuidance {
  std::string label;
  PointGuidance guidance;
};

struct PathGuidance {
  std::string label;
  TrajectoryGuidance guidance;
};

/// What the page may show now.
struct ViewState {
  std::uint64_t seq = 0;
  Visibility visibility = Visibility::no_data;
  std::chrono::nanoseconds age{0};
  /// The latest frame, if any: when it was measured (Unix time, ms), and every tool's status.
  std::optional<double> frame_wall_ms;
  std::vector<TrackedTool> tools;
  std::string tools_frame;
  /// Only when visibility is ok: the tip and the pointing direction in the image, and guidance.
  Eigen::Vector3d tip_lps_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d pointing_lps = Eigen::Vector3d::Zero();
  std::vector<TargetGuidance> targets;
  std::vector<PathGuidance> trajectories;
  WorkflowStatus workflow;
  std::optional<KeyboardStatus> keyboard;
  std::optional<ScriptStatus> script;
};

/// What one frame gives the caller to write and send.
struct FrameOutput {
  double t_s = 0.0;  ///< the frame's session time: seconds since the first frame
  PointerView view;  ///< the pointer as this frame shows it, judged at the frame's own time
  /// To record: the frame itself, then the tip (<Pointer>Tip in the pointer's frame) and the
  /// registration (the reference in "Image"), each INVALID until it is known.
  std::vector<TrackingFrame> record;
  /// To stream, as PLUS names them for Slicer: the pointer against the reference (and its tip once
  /// calibrated), the tip in "Ras" (RAS image space) once registered too, and the reference in the
  /// tracker. A pointer not seen goes out as missing, never as its last pose.
  std::vector<TrackingFrame> stream;
};

class Session {
 public:
  Session(Plan plan, SessionOptions options);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// From the tracking thread.
  FrameOutput on_frame(const TrackingFrame& frame);
  /// From the view loop: the latest frame judged at `now`.
  [[nodiscard]] ViewState state(Clock::time_point now);
  /// A workflow action (streaming::web::kWorkflowActions): pivot.start, pivot.finish,
  /// registration.start [label: from that fiducial], registration.skip, registration.accept,
  /// surface.start, surface.finish, accuracy.start (label), cancel. invalid_argument names an unknown
  /// action; the workflow's own refusals pass through.
  Result<void> command(std::string_view action, const std::string& label = {});

  void set_script(std::shared_ptr<SessionScript> script);
  /// Starts the script, if there is one (the first page to connect calls it).
  void begin_script();

  [[nodiscard]] const std::shared_ptr<Workflow>& workflow() const { return workflow_; }
  [[nodiscard]] const Plan& plan() const { return plan_; }
  /// The setup as it is now (the tip and registration as learned so far).
  [[nodiscard]] PointerSetup setup() const;
  [[nodiscard]] bool tip_known() const;
  [[nodiscard]] bool registered() const;

 private:
  struct Learned;
  Plan plan_;
  std::shared_ptr<Learned> learned_;  ///< the setup as the workflows teach it (shared with their callbacks)
  std::shared_ptr<Workflow> workflow_;
  std::optional<KeyboardSetup> keyboard_;
  std::shared_ptr<SessionScript> script_;
  mutable std::mutex mutex_;  ///< guards what follows
  std::optional<TrackingFrame> latest_;
  std::optional<Clock::time_point> first_stamp_;
  KeyboardStatus keyboard_status_;
  std::uint64_t presses_ = 0;
  std::uint64_t seq_ = 0;
};

/// The CT's surface for surface registration: its isosurface at threshold_hu (VTK's flying edges on
/// the CT averaged to at most 2 million voxels) and that surface's distance field. Seconds of work:
/// callers build it on a thread of their own and hand it to Workflow::set_surface.
[[nodiscard]] Result<SurfaceTarget> build_surface_target(const Volume& ct, double threshold_hu);

}  // namespace ignav::navigation
